coadm_add_library(geometry
  SOURCES shapes.cpp mesh.cpp field.cpp
  DEPS coadm_core Eigen3::Eigen)
