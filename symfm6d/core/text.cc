#include "symfm6d/core/text.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace symfm6d::core {

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string NearestKey(const std::string& key, const std::vector<std::string>& valid) {
  SYMFM6D_CHECK(!valid.empty(), "NearestKey: no valid keys");
  return *std::min_element(valid.begin(), valid.end(), [&](const auto& x, const auto& y) {
    return EditDistance(key, x) < EditDistance(key, y);
  });
}

std::vector<std::string> SplitList(const std::string& text, char separator) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find(separator, start);
    if (end == std::string::npos) end = text.size();
    std::string part = text.substr(start, end - start);
    const size_t first = part.find_first_not_of(" \t");
    const size_t last = part.find_last_not_of(" \t");
    if (first != std::string::npos) parts.push_back(part.substr(first, last - first + 1));
    start = end + 1;
  }
  return parts;
}

std::string Lossless(double value) {
  if (std::isnan(value)) return "nan";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string FormatInt(const char* format, int value) {
  char text[256];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

}  // namespace symfm6d::core
