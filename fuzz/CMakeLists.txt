# libFuzzer targets (clang only; added by the top-level CMakeLists.txt when
# SYMFM6D_BUILD_FUZZERS=ON). The libraries are instrumented with
# -fsanitize=fuzzer-no-link,address,undefined there; the targets link libFuzzer's main.
# Run one with scripts/fuzz.sh TARGET SECONDS (seed corpora in fuzz/corpus/<target>/).
function(symfm6d_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${SYMFM6D_WARNING_FLAGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

symfm6d_add_fuzzer(fuzz_models_info DEPS symfm6d_geometry)
symfm6d_add_fuzzer(fuzz_bop_scene DEPS symfm6d_io)
symfm6d_add_fuzzer(fuzz_mesh_ply DEPS symfm6d_mesh)
symfm6d_add_fuzzer(fuzz_mesh_obj DEPS symfm6d_mesh)
symfm6d_add_fuzzer(fuzz_ycb_meta DEPS symfm6d_io)
symfm6d_add_fuzzer(fuzz_image DEPS symfm6d_io)
symfm6d_add_fuzzer(fuzz_scene_config DEPS symfm6d_render)
# The experiment config loader lives in the torch-linking engine layer: this target builds the
# torch layers with clang against Debian's GCC-built LibTorch (same libstdc++ ABI).
symfm6d_add_fuzzer(fuzz_experiment_config DEPS symfm6d_engine)
target_compile_definitions(fuzz_experiment_config PRIVATE
  SYMFM6D_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs/train")
