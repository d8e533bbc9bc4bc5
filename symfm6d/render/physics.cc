#include "symfm6d/render/physics.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>
#include <btBulletDynamicsCommon.h>

namespace symfm6d::render {
namespace {

constexpr double kDensity = 600;        // kg/m³; only the mass ratios matter.
constexpr double kSettleWindowS = 0.1;  // Motion is measured over windows this long.
constexpr double kMinReleaseS = 0.3;    // Simulated at least this long after the walls go.
constexpr double kFallenBelowM = 0.02;  // A centre this far below the table top has fallen.
constexpr int kCylinderSides = 24;      // Cylinders collide as the hull of two 24-gons.

btVector3 ToBt(const Eigen::Vector3d& v) {
  return btVector3(static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()),
                   static_cast<btScalar>(v.z()));
}

btTransform ToBt(const geometry::Rigid3d& pose) {
  const Eigen::Quaterniond q(pose.rotation());
  return btTransform(btQuaternion(static_cast<btScalar>(q.x()), static_cast<btScalar>(q.y()),
                                  static_cast<btScalar>(q.z()), static_cast<btScalar>(q.w())),
                     ToBt(pose.translation()));
}

geometry::Rigid3d FromBt(const btTransform& transform) {
  const btQuaternion q = transform.getRotation();
  const Eigen::Quaterniond rotation = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
  const btVector3& t = transform.getOrigin();
  return geometry::Rigid3d::Unchecked(rotation.toRotationMatrix(),
                                      Eigen::Vector3d(t.x(), t.y(), t.z()));
}

// |signed volume| of a triangle mesh (exact for a closed, consistently oriented one).
double MeshVolume(const mesh::Mesh& mesh) {
  double volume = 0;
  for (int f = 0; f < mesh.faces.cols(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f));
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f));
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f));
    volume += a.dot(b.cross(c)) / 6;
  }
  return std::abs(volume);
}

std::vector<btVector3> BtPoints(const Eigen::Matrix3Xd& points) {
  std::vector<btVector3> out(points.cols());
  for (int k = 0; k < points.cols(); ++k) out[k] = ToBt(points.col(k));
  return out;
}

// The simplified convex hull (btShapeHull, ~42 directions) and its volume.
void SimplifiedHull(const Eigen::Matrix3Xd& vertices, Eigen::Matrix3Xd* points, double* volume) {
  const std::vector<btVector3> all = BtPoints(vertices);
  btConvexHullShape full(&all[0].x(), static_cast<int>(all.size()), sizeof(btVector3));
  full.setMargin(0);
  btShapeHull hull(&full);
  SYMFM6D_CHECK(hull.buildHull(0) && hull.numVertices() >= 4,
                "MakeCollisionShape: the convex hull of the mesh is degenerate (flat mesh?)");
  points->resize(3, hull.numVertices());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int k = 0; k < hull.numVertices(); ++k) {
    const btVector3& p = hull.getVertexPointer()[k];
    points->col(k) = Eigen::Vector3d(p.x(), p.y(), p.z());
    centroid += points->col(k);
  }
  centroid /= hull.numVertices();
  // Tetrahedra from an inner point: orientation-agnostic for a convex hull.
  *volume = 0;
  const unsigned int* index = hull.getIndexPointer();
  for (int t = 0; t < hull.numTriangles(); ++t) {
    const Eigen::Vector3d a = points->col(index[3 * t]) - centroid;
    const Eigen::Vector3d b = points->col(index[3 * t + 1]) - centroid;
    const Eigen::Vector3d c = points->col(index[3 * t + 2]) - centroid;
    *volume += std::abs(a.dot(b.cross(c))) / 6;
  }
}

// Points on the surface, at most `spacing` apart along each triangle (plus the vertices).
std::vector<Eigen::Vector3d> SampleSurface(const mesh::Mesh& mesh, double spacing) {
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < mesh.vertices.cols(); ++k) points.push_back(mesh.vertices.col(k));
  for (int f = 0; f < mesh.faces.cols(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f));
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f));
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f));
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int n = std::min(200, static_cast<int>(std::ceil(longest / spacing)));
    if (n <= 1) continue;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / n;
        points.push_back(a + u * (b - a) + v * (c - a));
      }
    }
  }
  return points;
}

// A hollow shell of boxes: the surface points binned into voxels, each run of occupied voxels
// along x one box (the bounds of its points, at least 6 mm thick).
std::vector<CollisionBox> BoxShell(const mesh::Mesh& mesh,
                                   const Eigen::Vector3d& lo,
                                   const Eigen::Vector3d& hi,
                                   int cells) {
  const Eigen::Vector3d extent = hi - lo;
  const double cell = extent.maxCoeff() / cells;
  Eigen::Vector3i dims;
  for (int a = 0; a < 3; ++a) dims[a] = std::max(1, static_cast<int>(std::ceil(extent[a] / cell)));
  const double inf = std::numeric_limits<double>::infinity();
  struct Bounds {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  };
  std::vector<Bounds> grid(static_cast<size_t>(dims.prod()));
  for (const Eigen::Vector3d& p : SampleSurface(mesh, cell / 3)) {
    Eigen::Vector3i index;
    for (int a = 0; a < 3; ++a) {
      index[a] = std::clamp(static_cast<int>(std::floor((p[a] - lo[a]) / cell)), 0, dims[a] - 1);
    }
    Bounds& bounds =
        grid[(static_cast<size_t>(index.z()) * dims.y() + index.y()) * dims.x() + index.x()];
    bounds.lo = bounds.lo.cwiseMin(p);
    bounds.hi = bounds.hi.cwiseMax(p);
  }
  std::vector<CollisionBox> boxes;
  constexpr double kMinHalf = 0.003;  // Thinner boxes make jittery contacts.
  for (int z = 0; z < dims.z(); ++z) {
    for (int y = 0; y < dims.y(); ++y) {
      Bounds run;
      for (int x = 0; x <= dims.x(); ++x) {
        const Bounds* bounds =
            x < dims.x() ? &grid[(static_cast<size_t>(z) * dims.y() + y) * dims.x() + x] : nullptr;
        if (bounds != nullptr && bounds->lo.x() < inf) {
          run.lo = run.lo.cwiseMin(bounds->lo);
          run.hi = run.hi.cwiseMax(bounds->hi);
          continue;
        }
        if (run.lo.x() < inf) {
          CollisionBox box;
          box.centre = 0.5 * (run.lo + run.hi);
          box.half_extents = (0.5 * (run.hi - run.lo)).cwiseMax(kMinHalf);
          boxes.push_back(box);
          run = Bounds();
        }
      }
    }
  }
  return boxes;
}

// Bullet's shape of a CollisionShape (owned by `owned`, which keeps children alive too).
btCollisionShape* MakeBtShape(const CollisionShape& shape,
                              double hull_margin,
                              std::vector<std::unique_ptr<btCollisionShape>>& owned) {
  auto keep = [&owned](btCollisionShape* s) {
    owned.emplace_back(s);
    return s;
  };
  auto offset = [&](btCollisionShape* child, const Eigen::Vector3d& centre) -> btCollisionShape* {
    if (centre.squaredNorm() < 1e-18) return child;
    auto* compound = static_cast<btCompoundShape*>(keep(new btCompoundShape(false, 1)));
    compound->addChildShape(btTransform(btQuaternion::getIdentity(), ToBt(centre)), child);
    return compound;
  };
  switch (shape.kind) {
    case CollisionShape::Kind::kBox:
      return offset(keep(new btBoxShape(ToBt(shape.box.half_extents))), shape.box.centre);
    case CollisionShape::Kind::kCylinder: {
      // Bullet's btCylinderShape let boxes sink into its mantle by up to 8 mm in our tests; the
      // hull of two 24-gons (within 0.9 % of the radius) kept it under 3 mm.
      std::vector<btVector3> points;
      const Eigen::Vector3d& h = shape.box.half_extents;
      for (int k = 0; k < kCylinderSides; ++k) {
        const double angle = 2 * M_PI * k / kCylinderSides;
        for (double z : {-h.z(), h.z()}) {
          points.push_back(ToBt(shape.box.centre + Eigen::Vector3d(h.x() * std::cos(angle),
                                                                   h.y() * std::sin(angle), z)));
        }
      }
      auto* hull =
          new btConvexHullShape(&points[0].x(), static_cast<int>(points.size()), sizeof(btVector3));
      hull->setMargin(static_cast<btScalar>(hull_margin));
      return keep(hull);
    }
    case CollisionShape::Kind::kHull: {
      const std::vector<btVector3> points = BtPoints(shape.hull_points);
      auto* hull =
          new btConvexHullShape(&points[0].x(), static_cast<int>(points.size()), sizeof(btVector3));
      hull->setMargin(static_cast<btScalar>(hull_margin));
      return keep(hull);
    }
    case CollisionShape::Kind::kCompound: {
      auto* compound = static_cast<btCompoundShape*>(
          keep(new btCompoundShape(true, static_cast<int>(shape.boxes.size()))));
      for (const CollisionBox& box : shape.boxes) {
        compound->addChildShape(btTransform(btQuaternion::getIdentity(), ToBt(box.centre)),
                                keep(new btBoxShape(ToBt(box.half_extents))));
      }
      return compound;
    }
  }
  SYMFM6D_THROW("MakeBtShape: unknown collision shape kind");
}

// A Bullet world that takes its bodies out before it is destroyed (bodies already taken out are
// simply deleted).
struct World {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  ~World() {
    for (int k = world.getNumCollisionObjects() - 1; k >= 0; --k) {
      world.removeCollisionObject(world.getCollisionObjectArray()[k]);
    }
  }
  btRigidBody* AddStatic(btCollisionShape* shape, const btTransform& pose, double friction) {
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape);
    info.m_startWorldTransform = pose;
    info.m_friction = static_cast<btScalar>(friction);
    bodies.push_back(std::make_unique<btRigidBody>(info));
    world.addRigidBody(bodies.back().get());
    return bodies.back().get();
  }
};

}  // namespace

const char* CollisionShapeKindName(CollisionShape::Kind kind) {
  switch (kind) {
    case CollisionShape::Kind::kBox:
      return "box";
    case CollisionShape::Kind::kCylinder:
      return "cylinder";
    case CollisionShape::Kind::kHull:
      return "hull";
    case CollisionShape::Kind::kCompound:
      return "compound";
  }
  return "?";
}

void CollisionShapeOptions::Check() const {
  SYMFM6D_CHECK(concave_ratio >= 0 && concave_ratio <= 1,
                "collision concave_ratio must be in [0, 1], got ", concave_ratio);
  SYMFM6D_CHECK(compound_cells >= 2 && compound_cells <= 64,
                "collision compound_cells must be in [2, 64], got ", compound_cells);
}

CollisionShape MakeCollisionShape(const mesh::Mesh& mesh, const CollisionShapeOptions& options) {
  options.Check();
  mesh.Check("MakeCollisionShape");
  const Eigen::Matrix3Xd& v = mesh.vertices;
  const Eigen::Vector3d lo = v.rowwise().minCoeff(), hi = v.rowwise().maxCoeff();
  const Eigen::Vector3d centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  CollisionShape shape;
  shape.radius = v.colwise().norm().maxCoeff();
  const double tolerance = std::max(1e-5, 1e-3 * (hi - lo).maxCoeff());
  const double mesh_volume = MeshVolume(mesh);
  double hull_volume = 0;
  SimplifiedHull(v, &shape.hull_points, &hull_volume);
  shape.volume = std::clamp(mesh_volume, 0.1 * hull_volume, hull_volume);

  // A box: every vertex on a face of the bounding box, and the mesh fills it.
  bool on_box = mesh_volume >= 0.97 * 8 * half.prod();
  for (int k = 0; k < v.cols() && on_box; ++k) {
    const Eigen::Vector3d d = (v.col(k) - lo).cwiseMin(hi - v.col(k));
    on_box = d.minCoeff() <= tolerance;
  }
  if (on_box) {
    shape.kind = CollisionShape::Kind::kBox;
    shape.box = {centre, half};
    shape.volume = 8 * half.prod();
    return shape;
  }
  // A z-axis cylinder: round in xy, every vertex on a cap or on the mantle, the mesh fills it.
  double radius = 0;
  for (int k = 0; k < v.cols(); ++k) {
    radius = std::max(radius, (v.col(k) - centre).head<2>().norm());
  }
  bool on_cylinder = std::abs(half.x() - half.y()) <= 0.01 * half.x() &&
                     std::abs(radius - half.x()) <= 0.01 * half.x() &&
                     mesh_volume >= 0.97 * M_PI * radius * radius * 2 * half.z();
  for (int k = 0; k < v.cols() && on_cylinder; ++k) {
    const Eigen::Vector3d p = v.col(k) - centre;
    on_cylinder = std::abs(p.z()) >= half.z() - tolerance ||
                  std::abs(p.head<2>().norm() - radius) <= tolerance;
  }
  if (on_cylinder) {
    shape.kind = CollisionShape::Kind::kCylinder;
    shape.box = {centre, Eigen::Vector3d(radius, radius, half.z())};
    shape.volume = M_PI * radius * radius * 2 * half.z();
    return shape;
  }
  if (mesh_volume < options.concave_ratio * hull_volume) {
    shape.kind = CollisionShape::Kind::kCompound;
    shape.boxes = BoxShell(mesh, lo, hi, options.compound_cells);
    return shape;
  }
  shape.kind = CollisionShape::Kind::kHull;
  return shape;
}

void PhysicsOptions::Check() const {
  SYMFM6D_CHECK(rate_hz >= 30 && rate_hz <= 2000, "physics rate_hz must be in [30, 2000], got ",
                rate_hz);
  SYMFM6D_CHECK(walls_s > 0 && walls_s <= 60, "physics walls_s must be in (0, 60], got ", walls_s);
  SYMFM6D_CHECK(release_s > 0 && release_s <= 60, "physics release_s must be in (0, 60], got ",
                release_s);
  SYMFM6D_CHECK(settle_linear_mps > 0, "physics settle_linear_mps must be positive, got ",
                settle_linear_mps);
  SYMFM6D_CHECK(settle_angular_rps > 0, "physics settle_angular_rps must be positive, got ",
                settle_angular_rps);
  SYMFM6D_CHECK(friction >= 0 && rolling_friction >= 0,
                "physics friction/rolling_friction must be >= 0, got ", friction, ", ",
                rolling_friction);
  SYMFM6D_CHECK(restitution >= 0 && restitution <= 1, "physics restitution must be in [0, 1], got ",
                restitution);
  SYMFM6D_CHECK(
      linear_damping >= 0 && linear_damping <= 1 && angular_damping >= 0 && angular_damping <= 1,
      "physics linear_damping/angular_damping must be in [0, 1], got ", linear_damping, ", ",
      angular_damping);
  SYMFM6D_CHECK(drop_gap_m >= 0, "physics drop_gap_m must be >= 0, got ", drop_gap_m);
  SYMFM6D_CHECK(hull_margin_m >= 0 && hull_margin_m <= 0.01,
                "physics hull_margin_m must be in [0, 0.01], got ", hull_margin_m);
}

DropResult SimulateDrop(const std::vector<DropBody>& bodies,
                        const DropArena& arena,
                        const PhysicsOptions& options) {
  options.Check();
  SYMFM6D_CHECK(arena.table_x > 0 && arena.table_y > 0 && arena.table_thickness > 0 &&
                    arena.walls_x > 0 && arena.walls_y > 0,
                "SimulateDrop: the table and wall sizes must be positive");
  World w;
  w.world.setGravity(btVector3(0, 0, btScalar(-9.81)));
  // The table: a slab with its top at z = 0.
  btCollisionShape* table = new btBoxShape(
      ToBt(Eigen::Vector3d(arena.table_x / 2, arena.table_y / 2, arena.table_thickness / 2)));
  w.shapes.emplace_back(table);
  w.AddStatic(table,
              btTransform(btQuaternion::getIdentity(),
                          btVector3(0, 0, static_cast<btScalar>(-arena.table_thickness / 2))),
              options.friction);
  // The walls: planes n·x = c facing inwards.
  std::vector<btRigidBody*> walls;
  const double wall_planes[4][4] = {{1, 0, 0, -arena.walls_x / 2},
                                    {-1, 0, 0, -arena.walls_x / 2},
                                    {0, 1, 0, -arena.walls_y / 2},
                                    {0, -1, 0, -arena.walls_y / 2}};
  for (const auto& plane : wall_planes) {
    btCollisionShape* shape = new btStaticPlaneShape(
        ToBt(Eigen::Vector3d(plane[0], plane[1], plane[2])), static_cast<btScalar>(plane[3]));
    w.shapes.emplace_back(shape);
    walls.push_back(w.AddStatic(shape, btTransform::getIdentity(), options.friction));
  }
  std::vector<btRigidBody*> dynamic;
  for (size_t i = 0; i < bodies.size(); ++i) {
    SYMFM6D_CHECK(bodies[i].shape != nullptr, "SimulateDrop: body ", i, " has no shape");
    const CollisionShape& shape = *bodies[i].shape;
    btCollisionShape* bt_shape = MakeBtShape(shape, options.hull_margin_m, w.shapes);
    const btScalar mass = static_cast<btScalar>(std::max(kDensity * shape.volume, 1e-3));
    btVector3 inertia(0, 0, 0);
    bt_shape->calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, bt_shape, inertia);
    info.m_startWorldTransform = ToBt(bodies[i].world_from_obj);
    info.m_friction = static_cast<btScalar>(options.friction);
    info.m_rollingFriction = static_cast<btScalar>(options.rolling_friction);
    info.m_spinningFriction = static_cast<btScalar>(options.rolling_friction);
    info.m_restitution = static_cast<btScalar>(options.restitution);
    info.m_linearDamping = static_cast<btScalar>(options.linear_damping);
    info.m_angularDamping = static_cast<btScalar>(options.angular_damping);
    w.bodies.push_back(std::make_unique<btRigidBody>(info));
    dynamic.push_back(w.bodies.back().get());
    w.world.addRigidBody(dynamic.back());
  }

  DropResult result;
  std::vector<bool> fallen(bodies.size(), false);
  const btScalar dt = static_cast<btScalar>(1.0 / options.rate_hz);
  const int window = std::max(1, static_cast<int>(std::lround(kSettleWindowS * options.rate_hz)));
  const double window_s = window / options.rate_hz;
  const double max_move = options.settle_linear_mps * window_s;
  const double max_turn = options.settle_angular_rps * window_s;
  // Steps until no body still in the world moved more than max_move or turned more than max_turn
  // over the last window (averaging out contact jitter), at least min_s and at most max_s.
  auto settle = [&](double min_s, double max_s) {
    const int max_steps = static_cast<int>(std::ceil(max_s * options.rate_hz));
    const int min_steps = static_cast<int>(std::ceil(min_s * options.rate_hz));
    std::vector<btTransform> before(dynamic.size());
    for (size_t i = 0; i < dynamic.size(); ++i) before[i] = dynamic[i]->getWorldTransform();
    for (int step = 1; step <= max_steps; ++step) {
      w.world.stepSimulation(dt, 1, dt);
      ++result.steps;
      for (size_t i = 0; i < dynamic.size(); ++i) {
        if (!fallen[i] && dynamic[i]->getWorldTransform().getOrigin().z() < -kFallenBelowM) {
          w.world.removeRigidBody(dynamic[i]);
          fallen[i] = true;
        }
      }
      if (step % window != 0) continue;
      bool all_rest = true;
      for (size_t i = 0; i < dynamic.size(); ++i) {
        const btTransform& now = dynamic[i]->getWorldTransform();
        if (!fallen[i] && all_rest) {
          const btQuaternion turn = now.getRotation() * before[i].getRotation().inverse();
          all_rest = (now.getOrigin() - before[i].getOrigin()).length() <= max_move &&
                     std::abs(turn.getAngleShortestPath()) <= max_turn;
        }
        before[i] = now;
      }
      if (all_rest && step >= min_steps) return true;
    }
    return false;
  };
  settle(0, options.walls_s);
  for (btRigidBody* wall : walls) w.world.removeRigidBody(wall);
  for (size_t i = 0; i < dynamic.size(); ++i) {
    if (!fallen[i]) dynamic[i]->activate(true);
  }
  result.settled = settle(kMinReleaseS, options.release_s);
  if (!result.settled) {
    for (size_t i = 0; i < dynamic.size(); ++i) {
      if (fallen[i]) continue;
      const btVector3 v = dynamic[i]->getLinearVelocity(), av = dynamic[i]->getAngularVelocity();
      SYMFM6D_LOG_DEBUG("physics: body {} ({}) not at rest: {:.4f} m/s, {:.3f} rad/s", i,
                        CollisionShapeKindName(bodies[i].shape->kind), v.length(), av.length());
    }
  }
  for (size_t i = 0; i < dynamic.size(); ++i) {
    const btTransform& pose = dynamic[i]->getWorldTransform();
    result.world_from_obj.push_back(FromBt(pose));
    const btVector3& t = pose.getOrigin();
    result.on_table.push_back(!fallen[i] && t.z() > 0 && std::abs(t.x()) < arena.table_x / 2 &&
                              std::abs(t.y()) < arena.table_y / 2);
  }
  return result;
}

ContactReport MeasureContacts(const std::vector<const Eigen::Matrix3Xd*>& vertices,
                              const std::vector<geometry::Rigid3d>& world_from_obj) {
  SYMFM6D_CHECK(vertices.size() == world_from_obj.size(),
                "MeasureContacts: one pose per vertex set expected");
  const size_t n = vertices.size();
  std::vector<std::vector<btVector3>> points(n);
  std::vector<std::unique_ptr<btConvexHullShape>> hulls;
  std::vector<btTransform> poses;
  ContactReport report;
  report.nearest_distance.assign(n, std::numeric_limits<double>::infinity());
  std::vector<Eigen::Vector3d> lo(n), hi(n);
  for (size_t i = 0; i < n; ++i) {
    SYMFM6D_CHECK(vertices[i] != nullptr && vertices[i]->cols() > 0, "MeasureContacts: object ", i,
                  " has no vertices");
    const Eigen::Matrix3Xd world = world_from_obj[i] * (*vertices[i]);
    report.lowest_z.push_back(world.row(2).minCoeff());
    report.max_penetration = std::max(report.max_penetration, -report.lowest_z.back());
    lo[i] = world.rowwise().minCoeff();
    hi[i] = world.rowwise().maxCoeff();
    points[i] = BtPoints(*vertices[i]);
    hulls.push_back(std::make_unique<btConvexHullShape>(
        &points[i][0].x(), static_cast<int>(points[i].size()), sizeof(btVector3)));
    hulls.back()->setMargin(0);
    poses.push_back(ToBt(world_from_obj[i]));
  }
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      // Boxes further apart than the current nearest distances cannot change them.
      const double gap = (lo[j] - hi[i]).cwiseMax(lo[i] - hi[j]).maxCoeff();
      if (gap > std::max(report.nearest_distance[i], report.nearest_distance[j])) continue;
      btVoronoiSimplexSolver simplex;
      btGjkEpaPenetrationDepthSolver epa;
      btGjkPairDetector detector(hulls[i].get(), hulls[j].get(), &simplex, &epa);
      btGjkPairDetector::ClosestPointInput input;
      input.m_transformA = poses[i];
      input.m_transformB = poses[j];
      btPointCollector output;
      detector.getClosestPoints(input, output, nullptr);
      if (!output.m_hasResult) continue;
      const double distance = output.m_distance;
      report.nearest_distance[i] = std::min(report.nearest_distance[i], distance);
      report.nearest_distance[j] = std::min(report.nearest_distance[j], distance);
      report.max_penetration = std::max(report.max_penetration, -distance);
    }
  }
  return report;
}

}  // namespace symfm6d::render
