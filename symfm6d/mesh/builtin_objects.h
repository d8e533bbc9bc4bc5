// The built-in object set: 21 procedural objects shaped after the YCB-Video objects (same ids,
// names, realistic dimensions), each with a procedural texture and exact symmetry ground truth,
// plus a few extra symmetric objects for SymMovCam-like mixes.
//
// Frames. Every model is in metres with its origin at the centre of its bounding box (the BOP
// convention), z up for objects that stand (cans, bottles, bowl, mug). Symmetries are obj_from_obj
// transforms in that frame (see geometry/symmetry.h).
//
// Symmetry ground truth. A declared symmetry maps the surface and its texture onto themselves; the
// discrete ones also map the vertex set onto itself. YCB-Video's mix is kept: exactly the five
// objects of its ADD(-S) set are symmetric (13 bowl: continuous about z; 16 wood block and
// 21 foam brick: the 8 rotations of a square prism; 19, 20 clamps: 2-fold). Cans, bottles, boxes
// and the marker carry printed labels that break their geometric symmetry; the mug has a handle.
#pragma once

#include "symfm6d/geometry/symmetry.h"
#include "symfm6d/mesh/mesh.h"

#include <string>
#include <vector>

namespace symfm6d::mesh {

struct BuiltinObject {
  int id = 0;        ///< YCB-Video class id (1-based; BOP ycbv obj_id) or 22+ for the extras.
  std::string name;  ///< YCB-Video name, e.g. "002_master_chef_can".
  Mesh mesh;         ///< Metres, bbox-centred, textured.
  geometry::ObjectSymmetry symmetry;  ///< Exact; empty for non-symmetric objects.
  /// The YCB-Video model's diameter, mm (formats_metrics.md §4); 0 for the extras.
  double ycb_diameter_mm = 0;
};

/// Options of the generators.
struct BuiltinOptions {
  int segments = 64;       ///< Segments around surfaces of revolution and tubes.
  int texture_size = 512;  ///< Pixels per texture chart side (each part has one chart).
  double box_edge = 0.02;  ///< Target edge length of box face grids, metres.
};

/// The 21 YCB-Video-like objects, ids 1..21 in YCB order. Deterministic.
std::vector<BuiltinObject> BuiltinObjects(const BuiltinOptions& options = {});

/// Extra objects with rich symmetry for harder (SymMovCam-like) mixes, ids 22..24:
/// 22 plain_can (continuous about z plus a 2-fold flip), 23 plain_box (three 2-fold axes),
/// 24 hex_prism (6-fold about z plus six 2-fold flips).
std::vector<BuiltinObject> ExtraSymmetricObjects(const BuiltinOptions& options = {});

/// One built-in object by YCB id (1..21) or extra id (22..24); throws for an unknown id.
BuiltinObject BuiltinObjectById(int id, const BuiltinOptions& options = {});

}  // namespace symfm6d::mesh
