# symfm6d: multi-view 6D object pose estimation (SyMFM6D) in C++17 / LibTorch.
cmake_minimum_required(VERSION 3.18)
project(symfm6d VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SYMFM6D_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SYMFM6D_BUILD_APPS "Build the command-line apps" ON)
option(SYMFM6D_WERROR "Treat warnings as errors" OFF)
option(SYMFM6D_USE_CCACHE "Use ccache when it is installed" ON)
option(SYMFM6D_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SYMFM6D_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only)" OFF)

if(SYMFM6D_USE_CCACHE)
  find_program(CCACHE_PROGRAM ccache)
  if(CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
    message(STATUS "symfm6d: using ccache (${CCACHE_PROGRAM})")
  endif()
endif()

# All dependency discovery lives in one place.
include(third_party/dependencies.cmake)

set(SYMFM6D_WARNING_FLAGS -Wall -Wextra)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false positives inside Eigen's fixed-size SVD (Eigen issue 2506).
  list(APPEND SYMFM6D_WARNING_FLAGS -Wno-maybe-uninitialized)
endif()
if(SYMFM6D_WERROR)
  list(APPEND SYMFM6D_WARNING_FLAGS -Werror)
endif()
if(SYMFM6D_SANITIZE)
  # Applies to every target defined below (all of them: the layers, apps, tests and fuzzers).
  # UB is fatal so that ctest sees it as a failure rather than a line in the log.
  # float-cast-overflow is not part of GCC's `undefined` group (clang's has it).
  set(SYMFM6D_SANITIZE_FLAGS -fsanitize=address,undefined,float-cast-overflow
                             -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_compile_options(${SYMFM6D_SANITIZE_FLAGS})
  add_link_options(${SYMFM6D_SANITIZE_FLAGS})
endif()
set(SYMFM6D_FUZZ OFF)
if(SYMFM6D_BUILD_FUZZERS)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # Coverage instrumentation and sanitizers for the library code the fuzzers reach; the fuzz
    # targets themselves link libFuzzer's main (fuzz/CMakeLists.txt).
    set(SYMFM6D_FUZZ ON)
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
  else()
    message(WARNING "symfm6d: SYMFM6D_BUILD_FUZZERS needs clang (libFuzzer); fuzzers not built")
  endif()
endif()

# symfm6d_add_library(NAME SOURCES ... DEPS ... [TORCH])
# One static library per layer. TORCH marks a layer that includes <torch/torch.h>; it gets the
# torch precompiled header, shared by every torch layer through REUSE_FROM.
function(symfm6d_add_library name)
  cmake_parse_arguments(ARG "TORCH" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SYMFM6D_WARNING_FLAGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  if(ARG_TORCH)
    target_link_libraries(${name} PUBLIC symfm6d::torch)
    symfm6d_use_torch_pch(${name})
  endif()
  add_library(symfm6d::${name} ALIAS ${name})
endfunction()

# Precompiled <torch/torch.h>: built once in symfm6d_pch and reused by every torch target.
function(symfm6d_use_torch_pch target)
  if(TARGET symfm6d_pch AND NOT target STREQUAL "symfm6d_pch")
    target_precompile_headers(${target} REUSE_FROM symfm6d_pch)
  endif()
endfunction()

add_library(symfm6d_pch STATIC ${PROJECT_SOURCE_DIR}/third_party/pch.cc)
target_link_libraries(symfm6d_pch PUBLIC symfm6d::torch)
target_compile_options(symfm6d_pch PRIVATE ${SYMFM6D_WARNING_FLAGS})
target_precompile_headers(symfm6d_pch PRIVATE <torch/torch.h>)

add_subdirectory(symfm6d)

if(SYMFM6D_BUILD_APPS)
  add_subdirectory(apps)
endif()

if(SYMFM6D_FUZZ)
  add_subdirectory(fuzz)
endif()

if(SYMFM6D_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
