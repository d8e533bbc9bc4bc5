#include "symfm6d/io/text_io.h"

#include "symfm6d/core/check.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace symfm6d::io {
namespace {

std::string Trim(const std::string& text) {
  const char* kSpace = " \t\r\n";
  const size_t begin = text.find_first_not_of(kSpace);
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(kSpace);
  return text.substr(begin, end - begin + 1);
}

}  // namespace

std::vector<std::string> ReadNonEmptyLines(const std::string& path) {
  std::error_code error;
  SYMFM6D_CHECK(std::filesystem::is_regular_file(path, error), "text file '", path,
                "' does not exist");
  std::ifstream stream(path);
  SYMFM6D_CHECK(stream.good(), "text file '", path, "' cannot be opened for reading");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(stream, line)) {
    line = Trim(line);
    if (!line.empty()) lines.push_back(line);
  }
  SYMFM6D_CHECK(!stream.bad(), "text file '", path, "': read error");
  return lines;
}

Eigen::MatrixXd ReadNumberTable(const std::string& path, int cols, int expected_rows) {
  SYMFM6D_CHECK(cols > 0, "ReadNumberTable: cols must be positive");
  std::error_code error;
  SYMFM6D_CHECK(std::filesystem::is_regular_file(path, error), "text file '", path,
                "' does not exist");
  std::ifstream stream(path);
  SYMFM6D_CHECK(stream.good(), "text file '", path, "' cannot be opened for reading");
  std::vector<double> values;
  std::string line;
  int line_number = 0;
  int rows = 0;
  while (std::getline(stream, line)) {
    ++line_number;
    std::istringstream tokens(line);
    std::string token;
    int count = 0;
    while (tokens >> token) {
      char* end = nullptr;
      const double value = std::strtod(token.c_str(), &end);
      SYMFM6D_CHECK(end != token.c_str() && *end == '\0' && std::isfinite(value), "text file '",
                    path, "' line ", line_number, ": '", token, "' is not a finite number");
      values.push_back(value);
      ++count;
    }
    if (count == 0) continue;
    SYMFM6D_CHECK(count == cols, "text file '", path, "' line ", line_number, ": expected ", cols,
                  " numbers, found ", count);
    ++rows;
  }
  SYMFM6D_CHECK(rows > 0, "text file '", path, "' holds no numbers");
  SYMFM6D_CHECK(expected_rows <= 0 || rows == expected_rows, "text file '", path, "': expected ",
                expected_rows, " rows of ", cols, " numbers, found ", rows);
  Eigen::MatrixXd table(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) table(r, c) = values[static_cast<size_t>(r) * cols + c];
  }
  return table;
}

}  // namespace symfm6d::io
