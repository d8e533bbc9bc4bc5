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
    SYMFM6D_BINARY_DIR="${PROJECT_BINARY_DIR}"
    SYMFM6D_PYTHON="${SYMFM6D_PYTHON}")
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
add_subdirectory(io)
add_subdirectory(mesh)
add_subdirectory(render)
add_subdirectory(models)
add_subdirectory(data)
add_subdirectory(losses)
add_subdirectory(distributed)
add_subdirectory(engine)
add_subdirectory(apps)

# Every layer includes only the layers its CMake target depends on (scripts/check_layers.py, with
# the system Python, python3 in install_deps.sh). The self-test first shows
# that the check finds an upward include.
add_test(NAME layer_check
         COMMAND bash -c "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --self-test && /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_SOURCE_DIR}")
