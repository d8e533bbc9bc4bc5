// Small text helpers for configuration errors.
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

}  // namespace symfm6d::core
