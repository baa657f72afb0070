coadm_add_library(eval
  SOURCES registry.cpp evaluation.cpp report.cpp jobs.cpp experiment.cpp paper.cpp
  DEPS coadm_rl coadm_planners coadm_metrics coadm_sim spdlog::spdlog fmt::fmt)
