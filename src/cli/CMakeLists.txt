coadm_add_library(cli
  SOURCES world_options.cpp cmd_sim.cpp cmd_metrics.cpp cmd_eval.cpp cmd_train.cpp
          cmd_experiment.cpp cmd_fly.cpp cmd_edgecloud.cpp cmd_launch.cpp cmd_view.cpp
  DEPS coadm_view coadm_onboard coadm_eval coadm_rl_learn coadm_edgecloud coadm_sim coadm_metrics CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)

add_executable(coadm main.cpp)
target_link_libraries(coadm PRIVATE coadm_cli)
coadm_warnings(coadm)
