# Thin command-line apps: parse flags, check options, call the library, report.
add_library(symfm6d_app_common STATIC common/app.cc common/bench_util.cc)
target_link_libraries(symfm6d_app_common PUBLIC symfm6d_core symfm6d_geometry CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_include_directories(symfm6d_app_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(symfm6d_app_common PRIVATE ${SYMFM6D_WARNING_FLAGS})

# symfm6d_add_app(NAME SOURCES ... DEPS ... [TORCH] [OUTPUT_NAME binary])
# OUTPUT_NAME names the binary when the target name must differ (symfm6d_eval is also a library).
function(symfm6d_add_app name)
  cmake_parse_arguments(ARG "TORCH" "OUTPUT_NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  if(ARG_OUTPUT_NAME)
    set_target_properties(${name} PROPERTIES OUTPUT_NAME ${ARG_OUTPUT_NAME})
  endif()
  target_link_libraries(${name} PRIVATE symfm6d_app_common ${ARG_DEPS})
  target_compile_options(${name} PRIVATE ${SYMFM6D_WARNING_FLAGS})
  if(ARG_TORCH)
    symfm6d_use_torch_pch(${name})
  endif()
endfunction()

symfm6d_add_app(symfm6d_pose_demo SOURCES pose_demo.cc DEPS symfm6d_eval symfm6d_tensor TORCH)
symfm6d_add_app(symfm6d_bench SOURCES bench.cc bench_stages.cc
                DEPS symfm6d_eval symfm6d_preprocess symfm6d_tensor symfm6d_models symfm6d_data
                     symfm6d_losses symfm6d_render TORCH)
symfm6d_add_app(symfm6d_export SOURCES export.cc DEPS symfm6d_engine symfm6d_models symfm6d_tensor TORCH)
symfm6d_add_app(symfm6d_generate SOURCES generate.cc DEPS symfm6d_render)
symfm6d_add_app(symfm6d_objects SOURCES objects.cc DEPS symfm6d_render)
symfm6d_add_app(symfm6d_train SOURCES train.cc DEPS symfm6d_engine TORCH)
symfm6d_add_app(symfm6d_eval_app SOURCES eval.cc DEPS symfm6d_engine TORCH OUTPUT_NAME symfm6d_eval)
symfm6d_add_app(symfm6d_infer SOURCES infer.cc DEPS symfm6d_engine TORCH)
symfm6d_add_app(symfm6d_dataset SOURCES dataset.cc DEPS symfm6d_engine TORCH)
symfm6d_add_app(symfm6d_compare SOURCES compare.cc DEPS symfm6d_eval symfm6d_io)
