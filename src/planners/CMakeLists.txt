# Classical baselines behind the decentralized sim::Policy interface. Each
# planner is one NAME.cpp/.hpp pair; the folder is globbed so planners can be
# added without editing this file.
file(GLOB COADM_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
coadm_add_library(planners
  SOURCES ${COADM_PLANNER_SOURCES}
  DEPS coadm_sim coadm_core NLopt::nlopt)
