#include "symfm6d/io/bop_results.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/text.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

namespace symfm6d::io {
namespace {

constexpr double kTimeTolerance = 0.001;  // inout.check_consistent_timings.

using core::Lossless;

std::string Trim(const std::string& text) {
  const char* kSpace = " \t\r\n";
  const size_t begin = text.find_first_not_of(kSpace);
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(kSpace);
  return text.substr(begin, end - begin + 1);
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  size_t begin = 0;
  while (true) {
    const size_t end = text.find(separator, begin);
    parts.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return parts;
}

std::vector<std::string> SplitWhitespace(const std::string& text) {
  std::vector<std::string> parts;
  std::istringstream stream(text);
  std::string part;
  while (stream >> part) parts.push_back(part);
  return parts;
}

// Where a parse error happened: "'file' line N".
struct Location {
  const std::string& what;
  int line;
};

std::ostream& operator<<(std::ostream& stream, const Location& location) {
  return stream << "BOP results '" << location.what << "' line " << location.line;
}

int ParseInt(const std::string& field, const char* name, const Location& location) {
  const std::string text = Trim(field);
  int value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  SYMFM6D_CHECK(
      !text.empty() && result.ec == std::errc() && result.ptr == text.data() + text.size(),
      location, ": ", name, " '", text, "' is not an integer");
  return value;
}

double ParseDouble(const std::string& token, const char* name, const Location& location) {
  const std::string text = Trim(token);
  SYMFM6D_CHECK(!text.empty(), location, ": ", name, " is empty");
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  SYMFM6D_CHECK(end == text.c_str() + text.size(), location, ": ", name, " '", text,
                "' is not a number");
  SYMFM6D_CHECK(std::isfinite(value), location, ": ", name, " '", text, "' is not finite");
  return value;
}

std::vector<double> ParseNumbers(const std::string& field,
                                 size_t count,
                                 const char* name,
                                 const Location& location) {
  const std::vector<std::string> tokens = SplitWhitespace(field);
  SYMFM6D_CHECK(tokens.size() == count, location, ": ", name, " has ", tokens.size(),
                " numbers, expected ", count, " separated by spaces");
  std::vector<double> values;
  for (const std::string& token : tokens) values.push_back(ParseDouble(token, name, location));
  return values;
}

BopResult ParseLine(const std::string& line,
                    const Location& location,
                    geometry::RotationRepairs* repairs) {
  const std::vector<std::string> fields = Split(line, ',');
  SYMFM6D_CHECK(fields.size() == 7, location, ": ", fields.size(),
                " comma-separated fields, expected 7 (", kBopResultsHeader, ")");
  BopResult result;
  result.scene_id = ParseInt(fields[0], "scene_id", location);
  result.im_id = ParseInt(fields[1], "im_id", location);
  result.obj_id = ParseInt(fields[2], "obj_id", location);
  result.score = ParseDouble(fields[3], "score", location);
  const std::vector<double> r = ParseNumbers(fields[4], 9, "R", location);
  const std::vector<double> t = ParseNumbers(fields[5], 3, "t", location);
  result.time_s = ParseDouble(fields[6], "time", location);
  Eigen::Matrix3d R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  std::ostringstream what;
  what << location;
  // Exact rotations are projected as well, so that every pose holds an exact rotation.
  const Eigen::Matrix3d rotation = geometry::ProjectToRotation(
      geometry::RotationFromFile(R, what.str() + ": R '" + fields[4] + "'", repairs));
  result.cam_from_obj =
      geometry::Rigid3d(rotation, Eigen::Vector3d(t[0], t[1], t[2]) / 1000.0, what.str());
  return result;
}

}  // namespace

std::string BopResultsCsv(const std::vector<BopResult>& results) {
  std::map<std::pair<int, int>, std::pair<double, size_t>> image_times;
  std::string text = std::string(kBopResultsHeader) + "\n";
  for (size_t i = 0; i < results.size(); ++i) {
    const BopResult& result = results[i];
    SYMFM6D_CHECK(result.scene_id >= 0 && result.im_id >= 0 && result.obj_id >= 0,
                  "BopResultsCsv: result ", i, " has a negative id (scene_id ", result.scene_id,
                  ", im_id ", result.im_id, ", obj_id ", result.obj_id, ")");
    SYMFM6D_CHECK(std::isfinite(result.score), "BopResultsCsv: result ", i, " has score ",
                  result.score);
    SYMFM6D_CHECK(std::isfinite(result.time_s), "BopResultsCsv: result ", i, " has time ",
                  result.time_s);
    const Eigen::Matrix3d& R = result.cam_from_obj.rotation();
    const Eigen::Vector3d t_mm = result.cam_from_obj.translation() * 1000.0;
    SYMFM6D_CHECK(R.allFinite() && t_mm.allFinite(), "BopResultsCsv: result ", i,
                  " has a pose that is not finite");
    const auto [it, inserted] =
        image_times.try_emplace({result.scene_id, result.im_id}, result.time_s, i);
    SYMFM6D_CHECK(inserted || std::abs(it->second.first - result.time_s) <= kTimeTolerance,
                  "BopResultsCsv: results ", it->second.second, " and ", i, " of scene ",
                  result.scene_id, " image ", result.im_id, " have times ", it->second.first,
                  " and ", result.time_s, " s; BOP requires one time per image");
    text += std::to_string(result.scene_id) + "," + std::to_string(result.im_id) + "," +
            std::to_string(result.obj_id) + "," + Lossless(result.score) + ",";
    for (int k = 0; k < 9; ++k) text += (k ? " " : "") + Lossless(R(k / 3, k % 3));
    text += ",";
    for (int k = 0; k < 3; ++k) text += (k ? " " : "") + Lossless(t_mm(k));
    text += "," + Lossless(result.time_s) + "\n";
  }
  return text;
}

void WriteBopResultsCsv(const std::string& path, const std::vector<BopResult>& results) {
  std::string text;
  try {
    text = BopResultsCsv(results);
  } catch (const core::Error& error) {
    SYMFM6D_THROW("cannot write BOP results '", path, "': ", error.what());
  }
  core::WriteFileAtomic(path, text);
}

std::vector<BopResult> ParseBopResultsCsv(const std::string& text,
                                          const std::string& what,
                                          geometry::RotationRepairs* repairs) {
  std::vector<BopResult> results;
  geometry::RotationRepairs counted;
  const std::vector<std::string> lines = Split(text, '\n');
  bool header_seen = false;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string line = Trim(lines[i]);
    if (line.empty()) continue;
    const Location location{what, static_cast<int>(i + 1)};
    if (!header_seen) {
      std::string compact;  // The header with spaces around the fields removed.
      for (const std::string& field : Split(line, ',')) {
        compact += (compact.empty() ? "" : ",") + Trim(field);
      }
      SYMFM6D_CHECK(compact == kBopResultsHeader, location, ": expected the header '",
                    kBopResultsHeader, "', got '", line, "'");
      header_seen = true;
      continue;
    }
    results.push_back(ParseLine(line, location, &counted));
  }
  SYMFM6D_CHECK(header_seen, "BOP results '", what, "' is empty: expected the header '",
                kBopResultsHeader, "'");
  if (counted.projected > 0) SYMFM6D_LOG_WARNING("{}: {}", what, counted.Summary());
  if (repairs != nullptr) repairs->Merge(counted);
  return results;
}

std::vector<BopResult> ReadBopResultsCsv(const std::string& path,
                                         geometry::RotationRepairs* repairs) {
  std::error_code error;
  SYMFM6D_CHECK(std::filesystem::is_regular_file(path, error), "BOP results file '", path,
                "' does not exist");
  std::ifstream stream(path, std::ios::binary);
  SYMFM6D_CHECK(stream.good(), "BOP results file '", path, "' cannot be opened for reading");
  std::ostringstream text;
  text << stream.rdbuf();
  SYMFM6D_CHECK(!stream.bad(), "BOP results file '", path, "': read error");
  return ParseBopResultsCsv(text.str(), path, repairs);
}

}  // namespace symfm6d::io
