file(GLOB COADM_PLANNER_TESTS CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} *_test.cpp)
foreach(t ${COADM_PLANNER_TESTS})
  coadm_add_test(${t} coadm_planners)
endforeach()
