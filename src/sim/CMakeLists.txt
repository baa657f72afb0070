coadm_add_library(sim
  SOURCES airframe.cpp multirotor.cpp fixedwing.cpp formation.cpp config.cpp scenario.cpp
          observation.cpp actions.cpp reward.cpp reward_input.cpp comm.cpp sensing.cpp parking.cpp
          world.cpp scripted.cpp trajectory.cpp
          vec_env.cpp
  DEPS coadm_core coadm_geometry Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt)
