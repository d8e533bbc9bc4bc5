// Readers for symmetry files: the reference's symmetries.txt and BOP's models_info.json.
#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/geometry/symmetry.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace symfm6d::geometry {
namespace {

std::string Trim(const std::string& s) {
  const size_t begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const size_t end = s.find_last_not_of(" \t\r\n");
  return s.substr(begin, end - begin + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) out.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

// Parses a number, "nan", "inf"/"INF" (→ +inf); throws naming the location otherwise.
double ParseValue(const std::string& cell, const std::string& where) {
  std::string lower = cell;
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  if (lower == "nan" || lower.empty()) return std::nan("");
  if (lower == "inf" || lower == "+inf") return INFINITY;
  size_t used = 0;
  double value = 0;
  try {
    value = std::stod(cell, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  SYMFM6D_CHECK(used == cell.size(), where, ": '", cell, "' is not a number, nan or INF");
  return value;
}

}  // namespace

std::map<std::string, ObjectSymmetry> ReadReferenceSymmetries(const std::string& path) {
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), path, ": cannot open symmetries file");
  std::string line;
  SYMFM6D_CHECK(static_cast<bool>(std::getline(file, line)), path, ": empty symmetries file");
  const std::vector<std::string> header = SplitCsv(line);
  auto column = [&](const std::string& name) -> int {
    const auto it = std::find(header.begin(), header.end(), name);
    SYMFM6D_CHECK(it != header.end(), path, ": header has no column '", name, "'");
    return static_cast<int>(it - header.begin());
  };
  const int obj_col = column("obj");
  int rot_cols[3][3], n_cols[3], ctr_cols[3];
  const char* xyz[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    for (int d = 0; d < 3; ++d) {
      rot_cols[k][d] = column("rot" + std::to_string(k + 1) + "_" + xyz[d]);
    }
    n_cols[k] = column("n_rot" + std::to_string(k + 1));
    ctr_cols[k] = column(std::string("ctr_") + xyz[k]);
  }

  std::map<std::string, ObjectSymmetry> out;
  int line_number = 1;
  while (std::getline(file, line)) {
    ++line_number;
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    std::vector<std::string> cells = SplitCsv(line);
    const std::string where = path + ":" + std::to_string(line_number);
    SYMFM6D_CHECK(cells.size() <= header.size(), where, ": ", cells.size(), " columns, header has ",
                  header.size());
    if (cells.size() < header.size()) {
      // As pandas.read_csv, which the reference uses: missing trailing cells are NaN. The
      // reference's own file has such a row (036_wood_block).
      std::string missing;
      for (size_t c = cells.size(); c < header.size(); ++c) {
        missing += (missing.empty() ? "" : ", ") + header[c];
      }
      SYMFM6D_LOG_WARNING(
          "{}: {} columns, header has {}; the missing trailing cells ({}) are read "
          "as empty (nan)",
          where, cells.size(), header.size(), missing);
      cells.resize(header.size());
    }
    const std::string name = cells[obj_col];
    SYMFM6D_CHECK(!name.empty(), where, ": empty object name");
    SYMFM6D_CHECK(out.count(name) == 0, where, ": object '", name, "' listed twice");
    auto value = [&](int col) {
      return ParseValue(cells[col], where + " column '" + header[col] + "'");
    };
    Eigen::Vector3d centre(value(ctr_cols[0]), value(ctr_cols[1]), value(ctr_cols[2]));
    if (!centre.allFinite()) centre.setZero();
    ObjectSymmetry symmetry;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d axis(value(rot_cols[k][0]), value(rot_cols[k][1]),
                                 value(rot_cols[k][2]));
      const double n = value(n_cols[k]);
      const bool has_order = std::isinf(n) || (std::isfinite(n) && n >= 2);
      if (!has_order) {
        SYMFM6D_CHECK(std::isnan(n) || n == 0 || n == 1, where, ": n_rot", k + 1,
                      " must be an integer >= 2, INF, 0 or nan, got ", n);
        continue;
      }
      SYMFM6D_CHECK(axis.allFinite() && axis.norm() > 1e-9, where, ": n_rot", k + 1,
                    " is set but rot", k + 1, " is not a finite non-zero axis");
      if (std::isinf(n)) {
        symmetry.continuous.push_back({axis.normalized(), centre});
      } else {
        SYMFM6D_CHECK(n == std::floor(n) && n <= 360, where, ": n_rot", k + 1,
                      " must be an integer order, got ", n);
        symmetry.AddRotational({axis.normalized(), centre, static_cast<int>(n)});
      }
    }
    out[name] = symmetry;
  }
  return out;
}

std::map<int, BopModelInfo> ParseBopModelsInfo(const std::string& json_text,
                                               const std::string& what) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    SYMFM6D_THROW(what, ": invalid JSON (", e.what(), ")");
  }
  SYMFM6D_CHECK(root.is_object(), what, ": expected an object mapping object ids to records");
  std::map<int, BopModelInfo> out;
  auto vec3 = [](const nlohmann::json& j, const std::string& where) {
    SYMFM6D_CHECK(j.is_array() && j.size() == 3, where, " must be an array of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      SYMFM6D_CHECK(j[i].is_number(), where, "[", i, "] is not a number");
      v(i) = j[i].get<double>();
    }
    SYMFM6D_CHECK_FINITE(v, where);
    return v;
  };
  for (const auto& [key, record] : root.items()) {
    int obj_id = 0;
    size_t used = 0;
    try {
      obj_id = std::stoi(key, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    const std::string where = what + ": object \"" + key + "\"";
    SYMFM6D_CHECK(used == key.size() && !key.empty(), where, ": key is not an integer object id");
    SYMFM6D_CHECK(record.is_object(), where, ": record is not an object");
    BopModelInfo info;
    SYMFM6D_CHECK(record.contains("diameter") && record["diameter"].is_number(), where,
                  ": missing or non-numeric 'diameter'");
    info.diameter_mm = record["diameter"].get<double>();
    SYMFM6D_CHECK(std::isfinite(info.diameter_mm) && info.diameter_mm > 0, where,
                  ": diameter must be positive, got ", info.diameter_mm);
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      const std::string min_key = std::string("min_") + axes[i],
                        size_key = std::string("size_") + axes[i];
      if (record.contains(min_key)) {
        SYMFM6D_CHECK(record[min_key].is_number(), where, ": '", min_key, "' is not a number");
        info.min_mm(i) = record[min_key].get<double>();
      }
      if (record.contains(size_key)) {
        SYMFM6D_CHECK(record[size_key].is_number(), where, ": '", size_key, "' is not a number");
        info.size_mm(i) = record[size_key].get<double>();
      }
    }
    if (record.contains("symmetries_discrete")) {
      const auto& list = record["symmetries_discrete"];
      SYMFM6D_CHECK(list.is_array(), where, ": symmetries_discrete is not a list");
      for (size_t s = 0; s < list.size(); ++s) {
        const std::string sym_where = where + ": symmetries_discrete[" + std::to_string(s) + "]";
        SYMFM6D_CHECK(list[s].is_array() && list[s].size() == 16, sym_where,
                      " must be 16 numbers (row-major 4x4)");
        Eigen::Matrix4d m;
        for (int i = 0; i < 16; ++i) {
          SYMFM6D_CHECK(list[s][i].is_number(), sym_where, "[", i, "] is not a number");
          m(i / 4, i % 4) = list[s][i].get<double>();
        }
        SYMFM6D_CHECK((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() < 1e-6,
                      sym_where, ": last row must be [0 0 0 1]");
        info.symmetry.discrete.push_back(Rigid3d(RotationFromFile(m.block<3, 3>(0, 0), sym_where),
                                                 m.block<3, 1>(0, 3) * 1e-3, sym_where));
      }
    }
    if (record.contains("symmetries_continuous")) {
      const auto& list = record["symmetries_continuous"];
      SYMFM6D_CHECK(list.is_array(), where, ": symmetries_continuous is not a list");
      for (size_t s = 0; s < list.size(); ++s) {
        const std::string sym_where = where + ": symmetries_continuous[" + std::to_string(s) + "]";
        SYMFM6D_CHECK(list[s].is_object() && list[s].contains("axis") && list[s].contains("offset"),
                      sym_where, " must have 'axis' and 'offset'");
        ContinuousSymmetry c;
        c.axis = vec3(list[s]["axis"], sym_where + ".axis");
        SYMFM6D_CHECK(c.axis.norm() > 1e-9, sym_where, ".axis is zero");
        c.axis.normalize();
        c.offset = vec3(list[s]["offset"], sym_where + ".offset") * 1e-3;
        info.symmetry.continuous.push_back(c);
      }
    }
    out[obj_id] = info;
  }
  return out;
}

std::map<int, BopModelInfo> ReadBopModelsInfo(const std::string& path) {
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), path, ": cannot open models_info.json");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return ParseBopModelsInfo(buffer.str(), path);
}

}  // namespace symfm6d::geometry
