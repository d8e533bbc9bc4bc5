// Reading and writing meshes: PLY and OBJ (with textures), read through assimp, images through
// OpenCV.
//
// Units. A Mesh is in metres. ReadMesh multiplies every coordinate by `unit_scale`, so a BOP PLY
// (millimetres) is read with unit_scale = 0.001 (ReadBopPly); WriteMesh writes coordinates times
// `file_units_per_metre` (1000 for BOP, WriteBopPly).
//
// Textures. OBJ files get a material library `{stem}.mtl` with `map_Kd {stem}.png`; PLY files get
// per-vertex `texture_u`/`texture_v` and a `comment TextureFile {stem}.png` line, as BOP's models
// do. On reading, the diffuse texture of the first textured material is loaded relative to the
// model's folder (embedded textures are decoded too).
//
// Writing is atomic per file: each file is written to `path.tmp` and renamed, the model file
// last, so an interrupted write never leaves a model that names a missing texture.
#pragma once

#include "symfm6d/core/file_io.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/mesh/mesh.h"

#include <string>

namespace symfm6d::mesh {

/// Reads a PLY, OBJ or any other format assimp reads (OFF, STL, ...): triangulated, identical
/// vertices joined, so the vertex order is the order of first use by the faces and unreferenced
/// vertices are dropped (see CompactVertices); several meshes in one file are concatenated.
/// Coordinates are multiplied by `unit_scale` (0.001 for millimetre files). Normals are read when
/// present and otherwise computed (ComputeVertexNormals). Throws symfm6d::core::Error naming the
/// file when it is missing, unreadable, empty, has no faces, is truncated (a PLY whose data ends
/// before the counts its header declares), or names a material library or texture that does not
/// exist.
Mesh ReadMesh(const std::string& path, double unit_scale = 1.0);

/// Reads a BOP model (PLY in millimetres) into metres.
inline Mesh ReadBopPly(const std::string& path) { return ReadMesh(path, 0.001); }

/// Options of WriteMesh.
struct MeshWriteOptions {
  /// File units per metre: 1 for metres, 1000 for millimetres (BOP).
  double file_units_per_metre = 1.0;
  /// Write vertex normals (computed when the mesh has none).
  bool write_normals = true;
};

/// Writes an ASCII PLY (`.ply`) or OBJ (`.obj`, plus `.mtl`), chosen by the extension, and the
/// texture as `{stem}.png` next to it when the mesh has one. Checks the mesh first; throws naming
/// the file on any failure.
void WriteMesh(const Mesh& mesh, const std::string& path, const MeshWriteOptions& options = {});

/// A BOP model: ASCII PLY in millimetres with vertex normals, texture_u/texture_v and
/// `comment TextureFile` when textured.
void WriteBopPly(const Mesh& mesh, const std::string& path);

/// Writes `content` to `path` atomically (core/file_io.h).
using core::WriteFileAtomic;

/// Writes an image atomically (io/image_io.h).
using io::WriteImageAtomic;

}  // namespace symfm6d::mesh
