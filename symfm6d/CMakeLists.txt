# Library layers, bottom to top. Each layer is one static library and may depend only on the
# layers listed above it:
#   core      logging, checks, seeding, timers, progress bars          (no torch)
#   geometry  rigid transforms, cameras, depth, pose fitting, mean shift, symmetries (Eigen)
#   eval      ADD, ADD-S, AUC, BOP errors                               (Eigen, nanoflann)
#   tensor    tensor checks, devices, torch seeding, Eigen <-> torch    (torch)
#   preprocess depth hole filling, normals                            (OpenCV)
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(eval)
add_subdirectory(tensor)
add_subdirectory(preprocess)
# Layers under construction (made unconditional once they land).
foreach(layer mesh models)
  if(NOT SYMFM6D_SKIP_WIP AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
