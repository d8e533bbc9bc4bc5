symfm6d_add_library(symfm6d_preprocess
  SOURCES depth_fill.cc normals.cc neighbours.cc kdtree.cc self_knn.cc sampling.cc sample_builder.cc augment.cc
  DEPS symfm6d_geometry symfm6d::opencv)
# The neighbour searches' distances must round the same wherever they are computed (k-d tree
# seeds, leaves and boxes; the fusion's vectorised candidates): no fused multiply-adds, whatever
# -march or clone a build uses.
set_source_files_properties(kdtree.cc neighbours.cc self_knn.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# The bilateral blur's exp must vectorise; GCC if-converts its clamp only when floating-point
# comparisons may not trap (nothing here relies on traps; no value changes).
set_source_files_properties(depth_fill.cc PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
