#include "symfm6d/mesh/keypoints.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/mesh/mesh_io.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace symfm6d::mesh {
namespace {

std::string PointsText(const Eigen::Matrix3Xd& points) {
  std::ostringstream out;
  char line[96];
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    std::snprintf(line, sizeof(line), "%.9g %.9g %.9g\n", points(0, i), points(1, i), points(2, i));
    out << line;
  }
  return out.str();
}

}  // namespace

ObjectKeypoints FpsKeypoints(const Mesh& mesh, int num_keypoints, int num_samples, uint64_t seed) {
  SYMFM6D_CHECK(num_keypoints >= 1, "FpsKeypoints: num_keypoints must be >= 1, got ",
                num_keypoints);
  SYMFM6D_CHECK(num_samples >= num_keypoints, "FpsKeypoints: num_samples (", num_samples,
                ") must be >= num_keypoints (", num_keypoints, ")");
  const SurfaceSamples samples = SampleSurface(mesh, num_samples, seed);
  ObjectKeypoints out;
  out.keypoints = geometry::FarthestPointSample(samples.points, num_keypoints);
  const BoundingBox box = ComputeBoundingBox(mesh);
  out.centre = box.centre();
  out.corners = box.Corners();
  return out;
}

void WriteKeypointFiles(const std::string& folder,
                        const std::string& name,
                        const ObjectKeypoints& keypoints) {
  SYMFM6D_CHECK(!name.empty(), "WriteKeypointFiles: empty object name");
  SYMFM6D_CHECK(keypoints.keypoints.cols() > 0, "WriteKeypointFiles: ", name, ": no keypoints");
  namespace fs = std::filesystem;
  fs::create_directories(folder);
  const fs::path dir(folder);
  const std::string k = std::to_string(keypoints.keypoints.cols());
  WriteFileAtomic((dir / (name + "_" + k + "_kps.txt")).string(), PointsText(keypoints.keypoints));
  WriteFileAtomic((dir / (name + "_corners.txt")).string(), PointsText(keypoints.corners));
  WriteFileAtomic((dir / (name + "_center.txt")).string(),
                  PointsText(Eigen::Matrix3Xd(keypoints.centre)));
}

Eigen::Matrix3Xd ReadPointsTxt(const std::string& path) {
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), path, ": cannot open points file");
  std::vector<Eigen::Vector3d> points;
  std::string line;
  int line_number = 0;
  while (std::getline(file, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream words(line);
    Eigen::Vector3d p;
    std::string rest;
    SYMFM6D_CHECK(static_cast<bool>(words >> p.x() >> p.y() >> p.z()) && !(words >> rest), path,
                  ":", line_number, ": expected 'x y z', got '", line, "'");
    SYMFM6D_CHECK_FINITE(p, path, ":", line_number);
    points.push_back(p);
  }
  SYMFM6D_CHECK(!points.empty(), path, ": no points");
  Eigen::Matrix3Xd out(3, points.size());
  for (size_t i = 0; i < points.size(); ++i) out.col(i) = points[i];
  return out;
}

geometry::BopModelInfo ComputeBopModelInfo(const Mesh& mesh,
                                           const geometry::ObjectSymmetry& symmetry) {
  mesh.Check("ComputeBopModelInfo");
  symmetry.Check("ComputeBopModelInfo");
  geometry::BopModelInfo info;
  const BoundingBox box = ComputeBoundingBox(mesh);
  info.diameter_mm = 1000.0 * Diameter(mesh);
  info.min_mm = 1000.0 * box.min;
  info.size_mm = 1000.0 * box.size();
  info.symmetry = symmetry;
  return info;
}

std::string BopModelsInfoJson(const std::map<int, geometry::BopModelInfo>& models) {
  nlohmann::ordered_json root = nlohmann::ordered_json::object();
  for (const auto& [id, info] : models) {
    SYMFM6D_CHECK(info.diameter_mm > 0, "BopModelsInfoJson: object ", id, ": diameter must be > 0");
    info.symmetry.Check("BopModelsInfoJson: object " + std::to_string(id));
    nlohmann::ordered_json record;
    record["diameter"] = info.diameter_mm;
    record["min_x"] = info.min_mm.x();
    record["min_y"] = info.min_mm.y();
    record["min_z"] = info.min_mm.z();
    record["size_x"] = info.size_mm.x();
    record["size_y"] = info.size_mm.y();
    record["size_z"] = info.size_mm.z();
    if (!info.symmetry.discrete.empty()) {
      nlohmann::ordered_json list = nlohmann::ordered_json::array();
      for (const geometry::Rigid3d& s : info.symmetry.discrete) {
        Eigen::Matrix4d m = s.ToMatrix4();
        m.block<3, 1>(0, 3) *= 1000.0;
        nlohmann::ordered_json values = nlohmann::ordered_json::array();
        for (int r = 0; r < 4; ++r) {
          for (int c = 0; c < 4; ++c) values.push_back(m(r, c));
        }
        list.push_back(values);
      }
      record["symmetries_discrete"] = list;
    }
    if (!info.symmetry.continuous.empty()) {
      nlohmann::ordered_json list = nlohmann::ordered_json::array();
      for (const geometry::ContinuousSymmetry& s : info.symmetry.continuous) {
        const Eigen::Vector3d axis = s.axis.normalized();
        const Eigen::Vector3d offset = 1000.0 * s.offset;
        list.push_back({{"axis", {axis.x(), axis.y(), axis.z()}},
                        {"offset", {offset.x(), offset.y(), offset.z()}}});
      }
      record["symmetries_continuous"] = list;
    }
    root[std::to_string(id)] = record;
  }
  return root.dump(2) + "\n";
}

void WriteBopModelsInfo(const std::string& path,
                        const std::map<int, geometry::BopModelInfo>& models) {
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (!folder.empty()) std::filesystem::create_directories(folder);
  WriteFileAtomic(path, BopModelsInfoJson(models));
}

}  // namespace symfm6d::mesh
