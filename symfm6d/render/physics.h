// Rigid-body physics (Bullet) for placing objects in clutter: simplified collision shapes derived
// from meshes, a drop simulation onto a table, and a contact check of the result.
//
// World frame as in scene.h: metres, z up, the table top is the plane z = 0 centred at the
// origin. Bullet runs single-threaded in a world created per call, so a simulation is
// deterministic for its inputs (bit-identical poses run to run) and calls on different threads
// are independent. Bullet types stay inside physics.cc.
//
// Collision shapes (MakeCollisionShape), in the object frame:
//  - kBox: every vertex lies on its bounding box and the mesh fills it (a box primitive);
//  - kCylinder: a z-axis cylinder (x and y extents equal, vertices on the caps or the mantle,
//    the mesh fills the cylinder); it collides as the hull of two 24-gons (Bullet's own cylinder
//    let boxes sink into it);
//  - kCompound: a concave mesh (volume below `concave_ratio` of its convex hull's, e.g. the bowl
//    and the mug): boxes fitted to the sampled surface in a coarse voxel grid (one box per run of
//    occupied voxels along x, shrunk to the surface points it holds, at least 6 mm thick), a
//    hollow shell; objects can land inside the bowl or the mug;
//  - kHull: otherwise the convex hull, simplified by btShapeHull to at most ~42 vertices.
#pragma once

#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/mesh/mesh.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace symfm6d::render {

/// An axis-aligned box in the object frame, metres.
struct CollisionBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
};

/// A simplified collision shape of a mesh (object frame, metres).
struct CollisionShape {
  enum class Kind { kBox, kCylinder, kHull, kCompound };
  Kind kind = Kind::kHull;
  /// kBox, kCylinder: the centre and half extents (a cylinder's radius is half_extents.x(), its
  /// half height half_extents.z()).
  CollisionBox box;
  Eigen::Matrix3Xd hull_points;     ///< kHull: 3×K simplified hull vertices (K <= ~42).
  std::vector<CollisionBox> boxes;  ///< kCompound: the children.
  double volume = 0;                ///< Of the mesh (closed) or its hull, m³: the mass is ∝ it.
  double radius = 0;                ///< Bounding sphere about the object origin, metres.
};

const char* CollisionShapeKindName(CollisionShape::Kind kind);

struct CollisionShapeOptions {
  double concave_ratio = 0.6;  ///< Mesh volume / hull volume below this: a box compound.
  /// Voxels along the longest extent for compounds (6: the bowl is 26 boxes, the mug 33; 10
  /// doubled the physics time of a scene of the built-in objects).
  int compound_cells = 6;
  void Check() const;
};

/// Derives the collision shape of a (checked, non-empty) mesh.
CollisionShape MakeCollisionShape(const mesh::Mesh& mesh,
                                  const CollisionShapeOptions& options = {});

/// Simulation settings (keys of the `placement.physics` section).
struct PhysicsOptions {
  double rate_hz = 240;    ///< Key `rate_hz`: steps per simulated second (one substep each).
  double walls_s = 1.0;    ///< Key `walls_s`: most simulated seconds with the temporary walls.
  double release_s = 1.5;  ///< Key `release_s`: most simulated seconds after removing them.
  /// Key `settle_linear_mps`: at rest when no body moved faster than this on average over the
  /// last 0.1 s (an average, so that contact jitter does not count as motion), m/s.
  double settle_linear_mps = 0.02;
  double settle_angular_rps = 0.2;  ///< Key `settle_angular_rps`: and turned slower, rad/s.
  double friction = 0.6;            ///< Key `friction`.
  double rolling_friction = 0.01;   ///< Key `rolling_friction` (stops cans rolling forever).
  double restitution = 0.1;         ///< Key `restitution`.
  double linear_damping = 0.1;      ///< Key `linear_damping`.
  double angular_damping = 0.4;     ///< Key `angular_damping`.
  double drop_gap_m = 0.01;         ///< Key `drop_gap_m`: vertical gap between dropped objects.
  double hull_margin_m = 0.001;     ///< Key `hull_margin_m`: Bullet's margin of hull shapes.
  /// Throws core::Error naming the key of a value out of range.
  void Check() const;
};

/// The static scene of a drop: the table slab (top at z = 0) and the temporary walls (vertical
/// planes at x = ±walls_x/2, y = ±walls_y/2).
struct DropArena {
  double table_x = 1.2, table_y = 1.2, table_thickness = 0.04;
  double walls_x = 0.6, walls_y = 0.6;
};

/// One dropped body: its shape and its starting pose.
struct DropBody {
  const CollisionShape* shape = nullptr;
  geometry::Rigid3d world_from_obj;
};

struct DropResult {
  std::vector<geometry::Rigid3d> world_from_obj;  ///< Final poses, one per body.
  /// Per body: still on the table (its centre above z = 0 and over the table top, and it did not
  /// fall below the table during the simulation).
  std::vector<bool> on_table;
  bool settled = false;  ///< Every body on the table came to rest before release_s ran out.
  int steps = 0;         ///< Simulation steps taken (both phases).
};

/// Drops `bodies` onto the table: first inside the walls until every body rests (or walls_s
/// passed), then without walls for at least 0.3 s until every body rests again (or release_s
/// passed: not settled). Bodies that fall below the table are taken out of the simulation.
/// Deterministic for its inputs.
DropResult SimulateDrop(const std::vector<DropBody>& bodies,
                        const DropArena& arena,
                        const PhysicsOptions& options);

/// Contacts of posed meshes (convex hulls of all their vertices, so meaningful for convex
/// objects), for checking a placement.
struct ContactReport {
  std::vector<double> lowest_z;  ///< Per object: the lowest world z of its vertices, metres.
  /// Per object: the smallest signed distance to another object (negative: penetration), metres;
  /// +inf for a single object.
  std::vector<double> nearest_distance;
  double max_penetration = 0;  ///< The deepest penetration of any pair or into the table (>= 0).
};

ContactReport MeasureContacts(const std::vector<const Eigen::Matrix3Xd*>& vertices,
                              const std::vector<geometry::Rigid3d>& world_from_obj);

}  // namespace symfm6d::render
