coadm_add_library(geometry
  SOURCES geometry.cpp bullet_scene.cpp
  DEPS coadm_core Eigen3::Eigen PkgConfig::BULLET)
