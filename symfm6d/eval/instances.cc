#include "symfm6d/eval/instances.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/core/text.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace symfm6d::eval {
namespace {

constexpr const char* kHeader =
    "scene_id,im_id,class_id,occurrence,symmetric,add_m,adds_m,kp_err_m,kp_err_nearest_hyp_m";

}  // namespace

std::string InstanceKey::ToString() const {
  return "scene " + std::to_string(scene_id) + " image " + std::to_string(im_id) + " class " +
         std::to_string(class_id) + " (occurrence " + std::to_string(occurrence) + ")";
}

std::string InstancesCsv(const std::vector<InstanceRecord>& records) {
  std::string text = std::string(kHeader) + "\n";
  for (const InstanceRecord& r : records) {
    text += std::to_string(r.key.scene_id) + "," + std::to_string(r.key.im_id) + "," +
            std::to_string(r.key.class_id) + "," + std::to_string(r.key.occurrence) + "," +
            (r.symmetric ? "1" : "0") + "," + core::Lossless(r.add_m) + "," +
            core::Lossless(r.adds_m) + "," + core::Lossless(r.kp_err_m) + "," +
            core::Lossless(r.kp_err_nearest_hyp_m) + "\n";
  }
  return text;
}

void WriteInstancesCsv(const std::string& path, const std::vector<InstanceRecord>& records) {
  core::WriteFileAtomic(path, InstancesCsv(records));
}

std::vector<InstanceRecord> ReadInstancesCsv(const std::string& path) {
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), "instances file '", path, "' cannot be opened");
  std::string line;
  int line_number = 0;
  std::vector<InstanceRecord> records;
  std::set<InstanceKey> seen;
  bool header = false;
  while (std::getline(file, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number);
    if (!header) {
      SYMFM6D_CHECK(line == kHeader, where, ": expected the header '", kHeader, "'");
      header = true;
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream stream(line);
    std::string field;
    while (std::getline(stream, field, ',')) fields.push_back(field);
    SYMFM6D_CHECK(fields.size() == 9, where, ": ", fields.size(), " fields, expected 9");
    auto integer = [&](size_t i) {
      int value = 0;
      const auto [end, error] =
          std::from_chars(fields[i].data(), fields[i].data() + fields[i].size(), value);
      SYMFM6D_CHECK(error == std::errc() && end == fields[i].data() + fields[i].size(), where,
                    ": field ", i + 1, " '", fields[i], "' is not an integer");
      return value;
    };
    auto real = [&](size_t i) {
      char* end = nullptr;
      const double value = std::strtod(fields[i].c_str(), &end);
      SYMFM6D_CHECK(!fields[i].empty() && end == fields[i].c_str() + fields[i].size(), where,
                    ": field ", i + 1, " '", fields[i], "' is not a number");
      return value;
    };
    InstanceRecord r;
    r.key = {integer(0), integer(1), integer(2), integer(3)};
    const int symmetric = integer(4);
    SYMFM6D_CHECK(symmetric == 0 || symmetric == 1, where, ": symmetric must be 0 or 1");
    r.symmetric = symmetric == 1;
    r.add_m = real(5);
    r.adds_m = real(6);
    r.kp_err_m = real(7);
    r.kp_err_nearest_hyp_m = real(8);
    SYMFM6D_CHECK(r.add_m >= 0 && r.adds_m >= 0, where, ": ADD and ADD-S must be >= 0 or inf, got ",
                  fields[5], " and ", fields[6]);
    SYMFM6D_CHECK(seen.insert(r.key).second, where, ": ", r.key.ToString(), " is listed twice");
    records.push_back(r);
  }
  SYMFM6D_CHECK(header, "instances file '", path, "' is empty: expected the header '", kHeader,
                "'");
  return records;
}

}  // namespace symfm6d::eval
