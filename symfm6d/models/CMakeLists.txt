# models: the FFB6D / SyMFM6D network (torch::nn modules), model registry, state dicts and the
# parity weight rule.
symfm6d_add_library(symfm6d_models
  SOURCES input_contract.cc layers.cc sync_batch_norm.cc network.cc state_dict.cc export.cc config.cc
  DEPS symfm6d_tensor yaml-cpp
  TORCH)
