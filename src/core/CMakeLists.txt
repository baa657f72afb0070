coadm_add_library(core
  SOURCES thread_pool.cpp progress.cpp files.cpp yaml.cpp
  DEPS yaml-cpp fmt::fmt Threads::Threads)
