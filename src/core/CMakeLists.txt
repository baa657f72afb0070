coadm_add_library(core
  SOURCES thread_pool.cpp progress.cpp files.cpp yaml.cpp process.cpp format.cpp
  DEPS yaml-cpp fmt::fmt Threads::Threads)
target_compile_definitions(coadm_core PRIVATE COADM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
