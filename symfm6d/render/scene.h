// Scene content: the object catalogue and the placement of objects in clutter on a table.
//
// World frame: metres, z up; the table top is the plane z = 0, centred at the origin, its edges
// parallel to x and y. Objects rest on it (their lowest vertex at z = 0).
//
// Placement, two methods (PlacementOptions::method):
//  - physics (the default): the objects are dropped at random orientations and staggered heights
//    into the placement area and simulated with Bullet (physics.h) at 240 Hz until they rest
//    inside temporary walls around the area, then again without the walls; objects that left the
//    table are dropped. Clutter with stacking, leaning and strong occlusions. A scene with fewer
//    than objects_min objects left, or one that does not come to rest, is retried with a new
//    sub-seed (scene_attempts times).
//  - simple (no physics, microseconds): each object gets a stable resting face of its bounding box
//    (bottom-up with probability `upright_probability`, otherwise one of the six faces, drawn with
//    weight footprint area / height), a random yaw and a random position inside the placement
//    area; an object whose footprint (the oriented rectangle of its resting vertices, grown by
//    `gap_m`) overlaps one already placed is redrawn. No stacking or leaning.
#pragma once

#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/geometry/symmetry.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/mesh/mesh.h"
#include "symfm6d/render/physics.h"
#include "symfm6d/render/rasterizer.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::render {

/// One way an object can lie on the table: the rotation that puts a bounding-box face down, and
/// the resulting footprint.
struct RestPose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   ///< table_from_obj before the yaw.
  Eigen::Vector2d footprint_min = Eigen::Vector2d::Zero();  ///< xy of rotation·vertices, metres.
  Eigen::Vector2d footprint_max = Eigen::Vector2d::Zero();
  double min_z = 0;   ///< Lowest z of rotation·vertices, metres.
  double height = 0;  ///< Extent along z after the rotation, metres.
  double weight = 0;  ///< Footprint area / height: how likely the pose is drawn.
};

/// The six bounding-box faces as rest poses; index 0 is upright (the object's −z face down).
std::vector<RestPose> ComputeRestPoses(const mesh::Mesh& mesh);

/// An object type the generator can place.
struct CatalogueObject {
  int obj_id = 0;    ///< BOP obj_id (file obj_{obj_id:06d}.ply).
  std::string name;  ///< e.g. "002_master_chef_can".
  mesh::Mesh mesh;   ///< Metres, bbox-centred.
  geometry::ObjectSymmetry symmetry;
  RenderMesh render;
  std::vector<RestPose> rest_poses;
  CollisionShape collision;  ///< For physics placement.
};

/// Prepares a catalogue entry (checks the mesh, naming `name`).
CatalogueObject MakeCatalogueObject(int obj_id,
                                    std::string name,
                                    mesh::Mesh mesh,
                                    geometry::ObjectSymmetry symmetry);

/// The 21 built-in YCB-Video-like objects (ids 1..21), plus the extra symmetric ones (22..24)
/// when `with_extras`.
std::vector<CatalogueObject> BuiltinCatalogue(bool with_extras = false,
                                              const mesh::BuiltinOptions& options = {});

/// Which objects a dataset is made of (config section `objects`; symfm6d_generate's --extras,
/// --objects, --scans and --scan-size-cm override it).
struct ObjectSetOptions {
  bool extras = false;   ///< Key `objects.extras`: also the extra symmetric objects (ids 22-24).
  std::vector<int> ids;  ///< Key `objects.ids`: the object ids to use, in this order; empty: all.
  /// Key `objects.scans`: a folder whose every mesh becomes a non-symmetric object (ids 25, 26,
  /// ... in file-name order; scripts/fetch_scans.sh fills data/scans); empty: none.
  std::string scans;
  double scan_size_cm = 12;  ///< Key `objects.scan_size_cm`: longest side of each scan, 5-20 cm.
  void Check() const;
};

/// The built-in objects (plus the extras), plus every mesh of `options.scans`, restricted to
/// `options.ids` when given. Throws naming the key on an id that is not in the set or a folder
/// without meshes.
std::vector<CatalogueObject> MakeCatalogue(const ObjectSetOptions& options);

/// The table, metres.
struct TableOptions {
  double size_x = 1.2;  ///< Table top extent along x, centred at the origin.
  double size_y = 1.2;
  double thickness = 0.04;      ///< The slab below z = 0 (for the camera check).
  double texture_tile_m = 0.4;  ///< Texture repeat on the table top.
  void Check() const;
};

enum class PlacementMethod { kPhysics, kSimple };
/// "physics" or "simple"; throws core::Error naming `key` otherwise.
PlacementMethod ParsePlacementMethod(const std::string& text, const std::string& key);
const char* PlacementMethodName(PlacementMethod method);

struct PlacementOptions {
  PlacementMethod method = PlacementMethod::kPhysics;  ///< Key `method`.
  PhysicsOptions physics;                              ///< Section `physics` (method physics only).
  int objects_min = 8;                                 ///< Key `objects_min`.
  int objects_max = 16;                                ///< Key `objects_max`.
  /// Placement area (centred on the table), key `area_x`, metres; physics: the temporary walls.
  double area_x = 0.6;
  double area_y = 0.6;               ///< Key `area_y`.
  double gap_m = 0.004;              ///< Simple: minimal gap between footprints, metres.
  double upright_probability = 0.6;  ///< Simple.
  bool distinct = true;  ///< Each catalogue object at most once while the catalogue suffices.
  int attempts_per_object = 200;  ///< Simple.
  int scene_attempts = 8;         ///< Whole-scene retries (new sub-seed) before giving up.
  /// Throws core::Error naming the key when a value is out of range.
  void Check(const TableOptions& table) const;
};

/// An oriented rectangle on the table, metres.
struct Footprint {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();     ///< World xy.
  Eigen::Vector2d half_size = Eigen::Vector2d::Zero();  ///< Half extents along its own axes.
  double yaw = 0;  ///< Angle of its first axis from world x, radians.
};

/// True when the rectangles overlap (separating-axis test); touching counts as overlapping.
bool FootprintsOverlap(const Footprint& a, const Footprint& b);

struct PlacedObject {
  int catalogue_index = 0;
  int obj_id = 0;
  int rest_pose = 0;  ///< Index into CatalogueObject::rest_poses; −1 when placed by physics.
  geometry::Rigid3d world_from_obj;  ///< Simple: resting on z = 0; physics: as it came to rest.
  /// Simple: the resting footprint without the gap; physics: the axis-aligned xy bounds of the
  /// posed vertices (yaw 0).
  Footprint footprint;
};

/// Places between objects_min and objects_max objects (the count is drawn uniformly; physics may
/// end with fewer, but at least objects_min, when objects fall off the table). Simple: throws
/// core::Error naming `objects_min`, `area_x` and `area_y` when the objects cannot fit (checked
/// up front from footprint areas, and after every retry failed). Physics: throws core::Error
/// naming the keys when every one of scene_attempts drops left fewer than objects_min objects on
/// the table or did not come to rest. Deterministic for a given seed.
std::vector<PlacedObject> PlaceObjects(const std::vector<CatalogueObject>& catalogue,
                                       const PlacementOptions& options,
                                       const TableOptions& table,
                                       uint64_t seed);

}  // namespace symfm6d::render
