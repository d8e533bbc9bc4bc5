# Object meshes: the Mesh type, PLY/OBJ input and output, the built-in YCB-like objects and
# keypoint / models_info.json preparation, symmetry discovery, scanned meshes as objects. No torch.
symfm6d_add_library(symfm6d_mesh
  SOURCES mesh.cc mesh_io.cc builtin_objects.cc keypoints.cc symmetry_discovery.cc
          model_set.cc scanned_objects.cc
  DEPS symfm6d_eval symfm6d_geometry symfm6d_io assimp::assimp symfm6d::opencv
       nlohmann_json::nlohmann_json)
