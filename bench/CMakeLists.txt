# Benchmarks: one executable per file, each also smoke-run by CTest with a
# tiny time budget so they never rot (timings are not checked by tests).
function(coadm_add_bench source)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} benchmark::benchmark)
  coadm_warnings(${name})
  if(COADM_BUILD_TESTS)
    add_test(NAME bench_smoke_${name} COMMAND ${name} --benchmark_min_time=0.001)
  endif()
endfunction()

coadm_add_bench(geometry_bench.cpp coadm_bullet_mirror)
coadm_add_bench(sim_bench.cpp coadm_sim)
coadm_add_bench(metrics_bench.cpp coadm_metrics)
# One benchmark file per planner: planner_NAME_bench.cpp.
file(GLOB COADM_PLANNER_BENCHES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     planner_*_bench.cpp)
foreach(b ${COADM_PLANNER_BENCHES})
  coadm_add_bench(${b} coadm_planners)
endforeach()
coadm_add_bench(rl_bench.cpp coadm_rl_learn coadm_edgecloud)
target_precompile_headers(rl_bench REUSE_FROM coadm_rl_nets)
target_include_directories(rl_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # support/rl_items.hpp
coadm_add_bench(baselines_bench.cpp coadm_rl_learn)
target_precompile_headers(baselines_bench REUSE_FROM coadm_rl_nets)
target_include_directories(baselines_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # support/rl_items.hpp
coadm_add_bench(predict_bench.cpp coadm_rl_nets coadm_planners)
target_precompile_headers(predict_bench REUSE_FROM coadm_rl_nets)
coadm_add_bench(credit_bench.cpp coadm_rl GLPK::GLPK)
target_include_directories(credit_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # rl/credit/credit_lp_glpk.hpp
# The onboard module through its C interface, with the shipped actor (models/).
coadm_add_bench(onboard_bench.cpp coadm_onboard coadm_sim)
target_compile_definitions(onboard_bench PRIVATE COADM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Edge/cloud through a private redis-server (tests/support/redis_server.hpp).
coadm_add_bench(dist_bench.cpp coadm_edgecloud)
target_include_directories(dist_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
