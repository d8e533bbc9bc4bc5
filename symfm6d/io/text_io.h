// Small text files of the datasets: lists of items and whitespace-separated numeric tables.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace symfm6d::io {

/// The non-empty lines of a text file, trimmed of surrounding whitespace (and of a '\r').
/// Throws naming the file when it cannot be read.
std::vector<std::string> ReadNonEmptyLines(const std::string& path);

/// A table of numbers with `cols` whitespace-separated values per non-empty line, as rows × cols.
/// `expected_rows` > 0 also checks the row count. Throws naming the file and the line on a wrong
/// count or a value that is not a finite number.
Eigen::MatrixXd ReadNumberTable(const std::string& path, int cols, int expected_rows = 0);

}  // namespace symfm6d::io
