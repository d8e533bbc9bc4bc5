# One GoogleTest binary per library layer; tests/<layer>/ mirrors symfm6d/<layer>/.
include(GoogleTest)

add_library(symfm6d_test_main STATIC test_main.cc)
target_link_libraries(symfm6d_test_main PUBLIC symfm6d_core GTest::gtest GTest::gmock)
target_include_directories(symfm6d_test_main PUBLIC ${PROJECT_SOURCE_DIR})

# symfm6d_add_test(NAME SOURCES ... DEPS ... [TORCH])
function(symfm6d_add_test name)
  cmake_parse_arguments(ARG "TORCH" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE symfm6d_test_main ${ARG_DEPS})
  target_compile_options(${name} PRIVATE ${SYMFM6D_WARNING_FLAGS})
  target_compile_definitions(${name} PRIVATE
    SYMFM6D_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SYMFM6D_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(ARG_TORCH)
    symfm6d_use_torch_pch(${name})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()

add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(eval)
add_subdirectory(tensor)
add_subdirectory(preprocess)
add_subdirectory(apps)
foreach(layer mesh models)
  if(NOT SYMFM6D_SKIP_WIP AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
