// Triangle meshes of object models: geometry, optional per-vertex UVs and a texture image, and the
// helpers that object preparation needs (bounding box, diameter, area, surface sampling, normals).
//
// Frames and units. Vertices are object-frame points in metres (BOP files, in millimetres, are
// converted when read: see mesh_io.h). Faces are counter-clockwise seen from outside, so face
// normals (b − a) × (c − a) point outwards.
//
// Texture coordinates follow OBJ/OpenGL: u to the right, v up, (0, 0) the bottom-left corner of
// the image; the pixel of (u, v) in a W×H image is (u·W − 0.5, (1 − v)·H − 0.5) (pixel centres at
// integer coordinates). Textures are 8-bit BGR images (OpenCV's channel order).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace symfm6d::mesh {

struct Mesh {
  /// 3×N vertex positions, metres, object frame.
  Eigen::Matrix3Xd vertices;
  /// 3×F vertex indices per triangle, counter-clockwise seen from outside.
  Eigen::Matrix3Xi faces;
  /// 3×N unit vertex normals, or empty (0 columns) when unknown; see ComputeVertexNormals.
  Eigen::Matrix3Xd normals;
  /// 2×N per-vertex texture coordinates (u, v), or empty when the mesh has none.
  Eigen::Matrix2Xd uvs;
  /// The texture image (CV_8UC3, BGR), or empty. Requires uvs.
  cv::Mat texture;

  int num_vertices() const { return static_cast<int>(vertices.cols()); }
  int num_faces() const { return static_cast<int>(faces.cols()); }
  bool has_normals() const { return normals.cols() > 0; }
  bool has_uvs() const { return uvs.cols() > 0; }
  bool has_texture() const { return !texture.empty(); }

  /// Throws symfm6d::core::Error, naming `what`, when the mesh is empty, has no faces, has a face
  /// index out of range, non-finite values, normals or UVs whose count differs from N, a texture
  /// without UVs or a texture that is not CV_8UC3.
  void Check(const std::string& what = "mesh") const;
};

/// Axis-aligned bounding box, metres, object frame.
struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();

  Eigen::Vector3d centre() const { return 0.5 * (min + max); }
  Eigen::Vector3d size() const { return max - min; }
  /// The 8 corners in the order of FFB6D's get_3D_bbox / the reference's `{name}_corners.txt`:
  /// corner i has x = max if bit 2 of i is set, y = max if bit 1, z = max if bit 0. 3×8.
  Eigen::Matrix<double, 3, 8> Corners() const;
};

/// Bounding box of the columns of `points` (3×N, N >= 1).
BoundingBox ComputeBoundingBox(const Eigen::Matrix3Xd& points);
/// Bounding box of the mesh's vertices.
BoundingBox ComputeBoundingBox(const Mesh& mesh);

/// The largest distance between two columns of `points` (3×N, N >= 1), in their unit; BOP's
/// `diameter` (misc.calc_pts_diameter). Exact for N <= `exact_limit`. Above, it maximises over
/// candidate pairs drawn from the extreme points along 512 directions and a farthest-point sample,
/// then refines the best pair by alternating farthest-point queries over all points: a lower
/// bound that is exact unless the diameter's endpoints are not extreme along any sampled
/// direction (then within about 0.01 % for smooth shapes).
double Diameter(const Eigen::Matrix3Xd& points, int exact_limit = 5000);
/// Diameter of the mesh's vertices, metres.
double Diameter(const Mesh& mesh, int exact_limit = 5000);

/// Area of each face (1×F), m².
Eigen::VectorXd FaceAreas(const Mesh& mesh);
/// Total surface area, m².
double SurfaceArea(const Mesh& mesh);

/// Unit face normals (3×F), (b − a) × (c − a) normalised; zero for degenerate faces.
Eigen::Matrix3Xd FaceNormals(const Mesh& mesh);
/// Sets mesh.normals to the area-weighted mean of the normals of the faces around each vertex
/// (unit length; vertices on no face, or whose faces cancel, get (0, 0, 1)). Vertices are not
/// merged, so a sharp edge stays sharp where the mesh duplicates its vertices.
void ComputeVertexNormals(Mesh& mesh);

/// Points drawn uniformly on the surface (area-weighted faces, uniform barycentrics).
struct SurfaceSamples {
  Eigen::Matrix3Xd points;   ///< 3×n, metres, object frame.
  Eigen::Matrix3Xd normals;  ///< 3×n face normals (unit, outwards).
  Eigen::Matrix2Xd uvs;      ///< 2×n interpolated UVs, empty when the mesh has none.
  Eigen::VectorXi face_ids;  ///< n face indices.
};

/// n >= 1 samples uniformly on the surface of `mesh` (which must have positive area).
/// Deterministic for a given seed.
SurfaceSamples SampleSurface(const Mesh& mesh, int n, uint64_t seed);

/// Bilinear texture lookup at (u, v) (wrapped into [0, 1)); BGR in [0, 255]. Requires a texture.
Eigen::Vector3d SampleTexture(const cv::Mat& texture, double u, double v);

/// The same surface with its vertices in the order of first use by the faces and unreferenced
/// vertices dropped: the order ReadMesh returns, so a compacted mesh round-trips through
/// WriteMesh / ReadMesh with identical vertex indices.
Mesh CompactVertices(const Mesh& mesh);

/// The same surface with no edge longer than `max_edge_m` (> 0): every face is split at the
/// midpoint of its longest edge until its edges are short enough, and vertices at the same
/// position are merged. Faces are split independently of their neighbours, so the result can
/// have T-junctions; it is meant for its vertices, a point set that covers the surface with gaps
/// below max_edge_m (like BOP's models_eval; denser on thin faces, whose splits stay thin).
/// Positions only: no normals, UVs or texture.
Mesh SubdivideLongEdges(const Mesh& mesh, double max_edge_m);

/// Applies obj_new_from_obj = (rotation, translation) to the vertices and rotates the normals.
void TransformMesh(Mesh& mesh, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);

}  // namespace symfm6d::mesh
