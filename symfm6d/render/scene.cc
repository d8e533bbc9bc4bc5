#include "symfm6d/render/scene.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/random.h"
#include "symfm6d/mesh/scanned_objects.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>

namespace symfm6d::render {

std::vector<RestPose> ComputeRestPoses(const mesh::Mesh& mesh) {
  SYMFM6D_CHECK(mesh.num_vertices() > 0, "ComputeRestPoses: empty mesh");
  // Downward directions in the object frame; −z first (upright).
  const Eigen::Vector3d downs[6] = {-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(),
                                    -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX(),
                                    -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY()};
  std::vector<RestPose> poses;
  for (const Eigen::Vector3d& down : downs) {
    RestPose pose;
    if (down.isApprox(Eigen::Vector3d::UnitZ())) {
      pose.rotation = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    } else {
      pose.rotation =
          Eigen::Quaterniond::FromTwoVectors(down, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
    }
    const Eigen::Matrix3Xd rotated = pose.rotation * mesh.vertices;
    const Eigen::Vector3d lo = rotated.rowwise().minCoeff(), hi = rotated.rowwise().maxCoeff();
    pose.footprint_min = lo.head<2>();
    pose.footprint_max = hi.head<2>();
    pose.min_z = lo.z();
    pose.height = hi.z() - lo.z();
    const Eigen::Vector2d size = pose.footprint_max - pose.footprint_min;
    pose.weight = size.x() * size.y() / std::max(pose.height, 1e-6);
    poses.push_back(pose);
  }
  return poses;
}

CatalogueObject MakeCatalogueObject(int obj_id,
                                    std::string name,
                                    mesh::Mesh mesh,
                                    geometry::ObjectSymmetry symmetry) {
  SYMFM6D_CHECK(obj_id > 0, "catalogue object '", name, "': obj_id must be positive, got ", obj_id);
  mesh.Check("catalogue object '" + name + "'");
  if (!mesh.has_normals()) mesh::ComputeVertexNormals(mesh);
  CatalogueObject object;
  object.obj_id = obj_id;
  object.name = std::move(name);
  object.render = RenderMesh::FromMesh(mesh);
  object.rest_poses = ComputeRestPoses(mesh);
  try {
    object.collision = MakeCollisionShape(mesh);
  } catch (const core::Error& e) {
    SYMFM6D_THROW("catalogue object '", object.name, "': ", e.what());
  }
  object.mesh = std::move(mesh);
  object.symmetry = std::move(symmetry);
  return object;
}

std::vector<CatalogueObject> BuiltinCatalogue(bool with_extras,
                                              const mesh::BuiltinOptions& options) {
  std::vector<mesh::BuiltinObject> objects = mesh::BuiltinObjects(options);
  if (with_extras) {
    for (mesh::BuiltinObject& extra : mesh::ExtraSymmetricObjects(options)) {
      objects.push_back(std::move(extra));
    }
  }
  std::vector<CatalogueObject> catalogue;
  for (mesh::BuiltinObject& object : objects) {
    catalogue.push_back(MakeCatalogueObject(object.id, object.name, std::move(object.mesh),
                                            std::move(object.symmetry)));
  }
  return catalogue;
}

void ObjectSetOptions::Check() const {
  SYMFM6D_CHECK(scan_size_cm >= 5 && scan_size_cm <= 20,
                "objects.scan_size_cm must be in [5, 20], got ", scan_size_cm);
  for (size_t i = 0; i < ids.size(); ++i) {
    SYMFM6D_CHECK(std::find(ids.begin(), ids.begin() + i, ids[i]) == ids.begin() + i,
                  "objects.ids lists object ", ids[i], " twice");
  }
}

std::vector<CatalogueObject> MakeCatalogue(const ObjectSetOptions& options) {
  options.Check();
  std::vector<CatalogueObject> catalogue = BuiltinCatalogue(options.extras);
  if (!options.scans.empty()) {
    mesh::ScanOptions scan;
    scan.size_m = options.scan_size_cm / 100;
    for (mesh::ModelEntry& entry :
         mesh::LoadScannedObjects(options.scans, mesh::kFirstScanObjectId, scan)) {
      catalogue.push_back(MakeCatalogueObject(entry.id, entry.name, std::move(entry.mesh), {}));
    }
  }
  if (options.ids.empty()) return catalogue;
  std::vector<CatalogueObject> chosen;
  for (int id : options.ids) {
    auto it = std::find_if(catalogue.begin(), catalogue.end(),
                           [id](const CatalogueObject& object) { return object.obj_id == id; });
    SYMFM6D_CHECK(it != catalogue.end(), "objects.ids: no object ", id, " (1-21",
                  options.extras ? ", 22-24" : "; 22-24 with objects.extras",
                  options.scans.empty() ? "; 25+ with objects.scans" : "; scans from 25", ")");
    chosen.push_back(*it);
  }
  return chosen;
}

void TableOptions::Check() const {
  SYMFM6D_CHECK(size_x > 0 && size_y > 0, "table size_x/size_y must be positive, got ", size_x,
                ", ", size_y);
  SYMFM6D_CHECK(thickness > 0, "table thickness must be positive, got ", thickness);
  SYMFM6D_CHECK(texture_tile_m > 0, "table texture_tile_m must be positive, got ", texture_tile_m);
}

PlacementMethod ParsePlacementMethod(const std::string& text, const std::string& key) {
  if (text == "physics") return PlacementMethod::kPhysics;
  if (text == "simple") return PlacementMethod::kSimple;
  SYMFM6D_THROW(key, ": unknown placement method '", text, "' (physics or simple)");
}

const char* PlacementMethodName(PlacementMethod method) {
  return method == PlacementMethod::kPhysics ? "physics" : "simple";
}

void PlacementOptions::Check(const TableOptions& table) const {
  SYMFM6D_CHECK(objects_min >= 1, "objects_min must be >= 1, got ", objects_min);
  SYMFM6D_CHECK(objects_max >= objects_min, "objects_max (", objects_max,
                ") must be >= objects_min (", objects_min, ")");
  SYMFM6D_CHECK(area_x > 0 && area_y > 0, "area_x/area_y must be positive, got ", area_x, ", ",
                area_y);
  SYMFM6D_CHECK(area_x <= table.size_x && area_y <= table.size_y, "area_x × area_y (", area_x,
                " × ", area_y, " m) must fit on the table (", table.size_x, " × ", table.size_y,
                " m)");
  SYMFM6D_CHECK(gap_m >= 0, "gap_m must be >= 0, got ", gap_m);
  SYMFM6D_CHECK(upright_probability >= 0 && upright_probability <= 1,
                "upright_probability must be in [0, 1], got ", upright_probability);
  SYMFM6D_CHECK(attempts_per_object >= 1, "attempts_per_object must be >= 1");
  SYMFM6D_CHECK(scene_attempts >= 1, "scene_attempts must be >= 1");
  if (method == PlacementMethod::kPhysics) physics.Check();
}

bool FootprintsOverlap(const Footprint& a, const Footprint& b) {
  const Eigen::Vector2d axes[4] = {{std::cos(a.yaw), std::sin(a.yaw)},
                                   {-std::sin(a.yaw), std::cos(a.yaw)},
                                   {std::cos(b.yaw), std::sin(b.yaw)},
                                   {-std::sin(b.yaw), std::cos(b.yaw)}};
  const Eigen::Vector2d d = b.centre - a.centre;
  for (const Eigen::Vector2d& axis : axes) {
    const double ra = a.half_size.x() * std::abs(axis.dot(axes[0])) +
                      a.half_size.y() * std::abs(axis.dot(axes[1]));
    const double rb = b.half_size.x() * std::abs(axis.dot(axes[2])) +
                      b.half_size.y() * std::abs(axis.dot(axes[3]));
    if (std::abs(d.dot(axis)) > ra + rb) return false;
  }
  return true;
}

namespace {

int DrawRestPose(const CatalogueObject& object, double upright_probability, core::Rng& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (unit(rng) < upright_probability) return 0;
  std::vector<double> weights;
  for (const RestPose& pose : object.rest_poses) weights.push_back(pose.weight);
  std::discrete_distribution<int> pick(weights.begin(), weights.end());
  return pick(rng);
}

// The order in which catalogue objects are offered: a shuffled permutation, repeated when more
// objects than catalogue entries are wanted (or `distinct` is off).
std::vector<int> OfferOrder(const std::vector<CatalogueObject>& catalogue,
                            const PlacementOptions& options,
                            int wanted,
                            core::Rng& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<int> order;
  while (static_cast<int>(order.size()) < wanted + static_cast<int>(catalogue.size())) {
    std::vector<int> permutation(catalogue.size());
    std::iota(permutation.begin(), permutation.end(), 0);
    std::shuffle(permutation.begin(), permutation.end(), rng);
    if (!options.distinct) {
      for (int& index : permutation)
        index = static_cast<int>(unit(rng) * catalogue.size()) % static_cast<int>(catalogue.size());
    }
    order.insert(order.end(), permutation.begin(), permutation.end());
  }
  return order;
}

// One attempt at a whole scene; returns the objects placed (maybe fewer than wanted).
std::vector<PlacedObject> TryPlace(const std::vector<CatalogueObject>& catalogue,
                                   const PlacementOptions& options,
                                   int wanted,
                                   core::Rng& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::vector<int> order = OfferOrder(catalogue, options, wanted, rng);
  std::vector<PlacedObject> placed;
  const double half_gap = options.gap_m / 2;
  for (size_t next = 0; next < order.size() && static_cast<int>(placed.size()) < wanted; ++next) {
    const int index = order[next];
    const CatalogueObject& object = catalogue[index];
    for (int attempt = 0; attempt < options.attempts_per_object; ++attempt) {
      const int pose_index = DrawRestPose(object, options.upright_probability, rng);
      const RestPose& pose = object.rest_poses[pose_index];
      const double yaw = (2 * unit(rng) - 1) * M_PI;
      Footprint footprint;
      footprint.half_size = 0.5 * (pose.footprint_max - pose.footprint_min);
      footprint.yaw = yaw;
      const Eigen::Vector2d room =
          Eigen::Vector2d(options.area_x, options.area_y) / 2 -
          Eigen::Vector2d(footprint.half_size.x() * std::abs(std::cos(yaw)) +
                              footprint.half_size.y() * std::abs(std::sin(yaw)),
                          footprint.half_size.x() * std::abs(std::sin(yaw)) +
                              footprint.half_size.y() * std::abs(std::cos(yaw)));
      if (room.x() < 0 || room.y() < 0) continue;  // Does not fit the area at this yaw.
      footprint.centre =
          Eigen::Vector2d((2 * unit(rng) - 1) * room.x(), (2 * unit(rng) - 1) * room.y());
      Footprint grown = footprint;
      grown.half_size.array() += half_gap;
      bool free = true;
      for (const PlacedObject& other : placed) {
        Footprint other_grown = other.footprint;
        other_grown.half_size.array() += half_gap;
        if (FootprintsOverlap(grown, other_grown)) {
          free = false;
          break;
        }
      }
      if (!free) continue;
      const Eigen::Matrix3d yaw_rotation =
          Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector2d rest_centre = 0.5 * (pose.footprint_min + pose.footprint_max);
      Eigen::Vector3d translation;
      translation.head<2>() = footprint.centre - (yaw_rotation.topLeftCorner<2, 2>() * rest_centre);
      translation.z() = -pose.min_z;
      PlacedObject result;
      result.catalogue_index = index;
      result.obj_id = object.obj_id;
      result.rest_pose = pose_index;
      result.world_from_obj =
          geometry::Rigid3d::Unchecked(yaw_rotation * pose.rotation, translation);
      result.footprint = footprint;
      placed.push_back(result);
      break;
    }
  }
  return placed;
}

// A rotation drawn uniformly (Shoemake's method).
Eigen::Matrix3d RandomRotation(core::Rng& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double u1 = unit(rng), u2 = 2 * M_PI * unit(rng), u3 = 2 * M_PI * unit(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return Eigen::Quaterniond(b * std::cos(u3), a * std::sin(u2), a * std::cos(u2), b * std::sin(u3))
      .normalized()
      .toRotationMatrix();
}

struct DropAttempt {
  std::vector<PlacedObject> placed;  // The objects left on the table.
  int dropped = 0;                   // Objects dropped.
  bool settled = false;
  int steps = 0;
};

// One physics attempt: `wanted` objects at random orientations over the area, each dropped from
// just above the bounding spheres of those below it, then simulated.
DropAttempt TryDrop(const std::vector<CatalogueObject>& catalogue,
                    const PlacementOptions& options,
                    const TableOptions& table,
                    int wanted,
                    core::Rng& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::vector<int> order = OfferOrder(catalogue, options, wanted, rng);
  std::vector<DropBody> bodies;
  std::vector<int> indices;
  for (int k = 0; k < wanted; ++k) {
    const int index = order[k];
    const CollisionShape& shape = catalogue[index].collision;
    const double r = shape.radius;
    const Eigen::Vector2d room = (Eigen::Vector2d(options.area_x, options.area_y) / 2).array() - r;
    const Eigen::Vector2d xy((2 * unit(rng) - 1) * std::max(0.0, room.x()),
                             (2 * unit(rng) - 1) * std::max(0.0, room.y()));
    const Eigen::Matrix3d rotation = RandomRotation(rng);
    double z = r + options.physics.drop_gap_m;
    for (size_t j = 0; j < bodies.size(); ++j) {
      const double reach = r + bodies[j].shape->radius + options.physics.drop_gap_m;
      const Eigen::Vector3d& other = bodies[j].world_from_obj.translation();
      const double planar = (other.head<2>() - xy).norm();
      if (planar < reach) z = std::max(z, other.z() + std::sqrt(reach * reach - planar * planar));
    }
    bodies.push_back(
        {&shape, geometry::Rigid3d::Unchecked(rotation, Eigen::Vector3d(xy.x(), xy.y(), z))});
    indices.push_back(index);
  }
  DropArena arena;
  arena.table_x = table.size_x;
  arena.table_y = table.size_y;
  arena.table_thickness = table.thickness;
  arena.walls_x = options.area_x;
  arena.walls_y = options.area_y;
  const DropResult result = SimulateDrop(bodies, arena, options.physics);
  DropAttempt attempt;
  attempt.dropped = wanted;
  attempt.settled = result.settled;
  attempt.steps = result.steps;
  for (int k = 0; k < wanted; ++k) {
    if (!result.on_table[k]) continue;
    const CatalogueObject& object = catalogue[indices[k]];
    PlacedObject placed;
    placed.catalogue_index = indices[k];
    placed.obj_id = object.obj_id;
    placed.rest_pose = -1;
    placed.world_from_obj = result.world_from_obj[k];
    const Eigen::Matrix3Xd world = placed.world_from_obj * object.mesh.vertices;
    const Eigen::Vector2d lo = world.topRows<2>().rowwise().minCoeff();
    const Eigen::Vector2d hi = world.topRows<2>().rowwise().maxCoeff();
    placed.footprint = Footprint{0.5 * (lo + hi), 0.5 * (hi - lo), 0.0};
    attempt.placed.push_back(placed);
  }
  return attempt;
}

std::vector<PlacedObject> PlaceWithPhysics(const std::vector<CatalogueObject>& catalogue,
                                           const PlacementOptions& options,
                                           const TableOptions& table,
                                           int wanted,
                                           uint64_t seed) {
  DropAttempt last;
  for (int attempt = 0; attempt < options.scene_attempts; ++attempt) {
    core::Rng rng(core::DeriveSeed(seed, 1 + attempt));
    last = TryDrop(catalogue, options, table, wanted, rng);
    const int kept = static_cast<int>(last.placed.size());
    if (last.settled && kept >= options.objects_min) {
      SYMFM6D_LOG_DEBUG("physics placement: {} of {} objects on the table (attempt {}, {} steps)",
                        kept, wanted, attempt + 1, last.steps);
      return std::move(last.placed);
    }
    SYMFM6D_LOG_WARNING(
        "physics placement attempt {} of {}: {}; retrying with another seed", attempt + 1,
        options.scene_attempts,
        !last.settled ? std::string("the objects did not come to rest within "
                                    "placement.physics.release_s")
                      : std::to_string(kept) + " of " + std::to_string(wanted) +
                            " objects stayed on the table, fewer than placement.objects_min = " +
                            std::to_string(options.objects_min));
  }
  SYMFM6D_THROW("impossible placement: physics failed in all placement.scene_attempts = ",
                options.scene_attempts, " attempts; the last left ", last.placed.size(), " of ",
                last.dropped,
                " objects on the table (placement.objects_min = ", options.objects_min, ") and ",
                last.settled ? "came to rest" : "did not come to rest",
                "; lower placement.objects_min/objects_max, enlarge table.size_x/size_y, shrink "
                "placement.area_x/area_y, or raise placement.scene_attempts or "
                "placement.physics.release_s");
}

}  // namespace

std::vector<PlacedObject> PlaceObjects(const std::vector<CatalogueObject>& catalogue,
                                       const PlacementOptions& options,
                                       const TableOptions& table,
                                       uint64_t seed) {
  table.Check();
  options.Check(table);
  SYMFM6D_CHECK(!catalogue.empty(), "PlaceObjects: the object catalogue is empty");
  if (options.method == PlacementMethod::kPhysics) {
    core::Rng count_rng(core::DeriveSeed(seed, 0));
    const int wanted =
        std::uniform_int_distribution<int>(options.objects_min, options.objects_max)(count_rng);
    return PlaceWithPhysics(catalogue, options, table, wanted, seed);
  }
  // Up front: the objects_min smallest footprints (each object's smallest rest footprint) must fit
  // in the area at all.
  std::vector<double> smallest;
  for (const CatalogueObject& object : catalogue) {
    double best = std::numeric_limits<double>::infinity();
    for (const RestPose& pose : object.rest_poses) {
      const Eigen::Vector2d size =
          pose.footprint_max - pose.footprint_min + Eigen::Vector2d::Constant(options.gap_m);
      best = std::min(best, size.x() * size.y());
    }
    smallest.push_back(best);
  }
  std::sort(smallest.begin(), smallest.end());
  // A lower bound of the area the objects_min smallest objects need (repeats allowed when
  // `distinct` is off or the catalogue is too small).
  double needed = 0;
  const int n = static_cast<int>(smallest.size());
  for (int k = 0; k < options.objects_min; ++k) {
    needed += options.distinct && k < n ? smallest[k] : smallest[0];
  }
  const double area = options.area_x * options.area_y;
  SYMFM6D_CHECK(needed <= area, "impossible placement: objects_min = ", options.objects_min,
                " objects need at least ", needed, " m² of table but area_x × area_y is ", area,
                " m²; lower objects_min/objects_max or enlarge area_x/area_y");

  core::Rng count_rng(core::DeriveSeed(seed, 0));
  const int wanted =
      std::uniform_int_distribution<int>(options.objects_min, options.objects_max)(count_rng);
  std::vector<PlacedObject> best;
  for (int attempt = 0; attempt < options.scene_attempts; ++attempt) {
    core::Rng rng(core::DeriveSeed(seed, 1 + attempt));
    std::vector<PlacedObject> placed = TryPlace(catalogue, options, wanted, rng);
    if (static_cast<int>(placed.size()) == wanted) return placed;
    if (placed.size() > best.size()) best = std::move(placed);
  }
  SYMFM6D_CHECK(static_cast<int>(best.size()) >= options.objects_min, "impossible placement: only ",
                best.size(), " of objects_min = ", options.objects_min,
                " objects fit on area_x × area_y = ", options.area_x, " × ", options.area_y,
                " m after ", options.scene_attempts,
                " attempts; lower objects_min/objects_max or enlarge area_x/area_y");
  SYMFM6D_LOG_DEBUG("placement: {} of {} wanted objects fit", best.size(), wanted);
  return best;
}

}  // namespace symfm6d::render
