symfm6d_add_library(symfm6d_engine
  SOURCES checkpoint.cc lr_schedule.cc trainer.cc pose_estimation.cc
  DEPS symfm6d_losses nlohmann_json::nlohmann_json
  TORCH)
