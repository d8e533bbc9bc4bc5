symfm6d_add_library(symfm6d_engine
  SOURCES checkpoint.cc lr_schedule.cc trainer.cc pose_estimation.cc experiment.cc
          data_source.cc evaluator.cc visualize.cc
  DEPS symfm6d_losses symfm6d_data symfm6d_distributed nlohmann_json::nlohmann_json yaml-cpp
  TORCH)
