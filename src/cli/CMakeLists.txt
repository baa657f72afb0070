coadm_add_library(cli
  SOURCES world_options.cpp cmd_sim.cpp
  DEPS coadm_sim CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
add_executable(coadm main.cpp)
target_link_libraries(coadm PRIVATE coadm_cli)
coadm_warnings(coadm)
