// Real scanned meshes as objects: the Stanford bunny, armadillo and dragons that
// scripts/fetch_scans.sh writes to data/scans/ (or any other untextured mesh in arbitrary units).
//
// A scan is cleaned (unreferenced vertices and degenerate or repeated faces dropped), centred on
// its bounding box (the BOP convention), scaled so that its longest bounding-box side is a given
// size, decimated by vertex clustering when it has more faces than the renderer should draw per
// object, and given a procedural texture through a box projection (each face is projected along the
// axis its normal is closest to, into one of 6 charts of a 3×2 atlas; vertices shared by charts are
// duplicated, keeping the normals of the unsplit surface). Scans are asymmetric: their symmetry
// ground truth is none (tests/mesh/symmetry_discovery_test.cc checks that discovery agrees).
//
// Frames and units: object frame, metres (after scaling); the input's units do not matter.
#pragma once

#include "symfm6d/mesh/mesh.h"
#include "symfm6d/mesh/model_set.h"

#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::mesh {

/// Object ids of scans start here (the built-in objects use 1..24).
constexpr int kFirstScanObjectId = 25;

struct ScanOptions {
  double size_m = 0.12;     ///< Longest bounding-box side after scaling, metres (> 0, <= 2).
  int max_faces = 20000;    ///< Decimate (vertex clustering) above this many faces; 0: never.
  bool add_texture = true;  ///< Give a mesh without a texture the procedural one (else keep it).
  int texture_size = 512;   ///< Side of the texture atlas, pixels (>= 64).
  uint64_t seed = 0;        ///< Pattern seed, mixed with the object's name.

  void Check() const;
};

/// The vertex clustering decimation: vertices are merged per cubic cell of side `cell_m` (in the
/// mesh's units) into their mean; faces that collapse (two corners in one cell) and repeated faces
/// are dropped. UVs, normals and texture are dropped (recompute them). Requires cell_m > 0.
Mesh ClusterVertices(const Mesh& mesh, double cell_m);

/// ClusterVertices with the first cell, grown in 10 % steps from 0.8 × the estimate
/// sqrt(2 · area / max_faces), that leaves at most `max_faces` faces; the mesh itself when it has
/// no more than that. Requires max_faces >= 100.
Mesh DecimateToFaces(const Mesh& mesh, int max_faces);

/// Cleans, centres, scales, decimates and textures `raw` as described above; `name` names the
/// mesh in errors and seeds the pattern. A mesh that has a texture keeps it (and its UVs); it is
/// an error when it also has more than max_faces faces (decimation would lose the texture).
/// Throws naming `name` when the mesh is empty or has no face of positive area.
Mesh PrepareScan(const Mesh& raw, const std::string& name, const ScanOptions& options = {});

/// Every mesh of `folder` (ReadModelFolder: .ply/.obj/.off/.stl, sorted by file name, names the
/// file stems), prepared with PrepareScan, with ids first_id, first_id + 1, ... in that order and
/// no symmetry. Throws naming the folder when it does not exist or holds no mesh (run
/// scripts/fetch_scans.sh for data/scans), naming the file when one fails to load.
std::vector<ModelEntry> LoadScannedObjects(const std::string& folder,
                                           int first_id = kFirstScanObjectId,
                                           const ScanOptions& options = {});

}  // namespace symfm6d::mesh
