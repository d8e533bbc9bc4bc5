symfm6d_add_library(symfm6d_core
  SOURCES logging.cc check.cc random.cc progress.cc timer.cc file_io.cc text.cc
  DEPS spdlog::spdlog Threads::Threads)
# Debug messages are compiled in; the run-time level (SetLogLevel) decides what is shown.
target_compile_definitions(symfm6d_core PUBLIC SPDLOG_ACTIVE_LEVEL=SPDLOG_LEVEL_DEBUG)
