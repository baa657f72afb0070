coadm_add_library(metrics
  SOURCES metrics.cpp
  DEPS coadm_sim nlohmann_json::nlohmann_json)
