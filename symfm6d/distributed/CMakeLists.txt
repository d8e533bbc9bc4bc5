# distributed: c10d process groups (TCPStore rendezvous with torchrun's environment, Gloo on CPU,
# NCCL on CUDA builds that have it), bucketed gradient all-reduce, the local launcher.
symfm6d_add_library(symfm6d_distributed
  SOURCES process_group.cc gradient_sync.cc launch.cc
  DEPS symfm6d_tensor
  TORCH)
if(SYMFM6D_HAVE_GLOO)
  target_compile_definitions(symfm6d_distributed PRIVATE USE_C10D_GLOO SYMFM6D_HAVE_GLOO)
  if(SYMFM6D_GLOO_LIBRARY)
    target_link_libraries(symfm6d_distributed PUBLIC ${SYMFM6D_GLOO_LIBRARY})
  endif()
endif()
if(SYMFM6D_HAVE_NCCL)
  target_compile_definitions(symfm6d_distributed PRIVATE USE_C10D_NCCL SYMFM6D_HAVE_NCCL)
  target_include_directories(symfm6d_distributed SYSTEM PRIVATE ${SYMFM6D_NCCL_INCLUDE_DIR})
endif()
