// Small text helpers: configuration errors, lists, numbered names.
#pragma once

#include <string>
#include <vector>

namespace symfm6d::core {

/// Levenshtein distance between `a` and `b`.
size_t EditDistance(const std::string& a, const std::string& b);

/// The entry of `valid` (non-empty) closest to `key` by EditDistance; the first of equals.
std::string NearestKey(const std::string& key, const std::vector<std::string>& valid);

/// Splits "1,2, 3" at `separator`, trimming spaces; empty parts are dropped.
std::vector<std::string> SplitList(const std::string& text, char separator = ',');

/// The shortest decimal that reads back to the same double (std::to_chars); "inf", "-inf" and
/// "nan" for the values that are not finite.
std::string Lossless(double value);

/// `format` with one int conversion filled in, e.g. FormatInt("frame%04d.jpg", 7) ==
/// "frame0007.jpg" (file and folder names of the dataset layouts; at most 255 characters).
std::string FormatInt(const char* format, int value);

}  // namespace symfm6d::core
