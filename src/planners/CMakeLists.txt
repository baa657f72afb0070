# Classical baselines behind the decentralized sim::Policy interface. Each
# planner is one NAME.cpp/.hpp pair; the folder is globbed so planners can be
# added without editing this file. COADM_PLANNERS_ONLY (a list of names)
# restricts the build to those planners plus common/registry code, for
# working on one planner while others are being edited.
file(GLOB COADM_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(COADM_PLANNERS_ONLY)
  set(kept)
  foreach(f ${COADM_PLANNER_SOURCES})
    get_filename_component(n ${f} NAME_WE)
    if(n STREQUAL "common" OR n IN_LIST COADM_PLANNERS_ONLY)
      list(APPEND kept ${f})
    endif()
  endforeach()
  set(COADM_PLANNER_SOURCES ${kept})
endif()
coadm_add_library(planners
  SOURCES ${COADM_PLANNER_SOURCES}
  DEPS coadm_sim coadm_core NLopt::nlopt)
