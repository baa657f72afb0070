# libtorch networks of the learner and the prediction network's libtorch twin
# (training), kept in their own library so that only these translation units
# include torch (with a precompiled header). The prediction network's graphs
# and Eigen inference are torch-free and live in coadm_rl (rl/predict).
coadm_add_library(rl_nets
  SOURCES nets.cpp predictor_net.cpp
  DEPS coadm_rl ${TORCH_LIBRARIES})
target_precompile_headers(coadm_rl_nets PRIVATE torch_pch.hpp)
# Not linked into the Python module; its flags match the executables sharing its header (cmake/coadm.cmake).
set_target_properties(coadm_rl_nets PROPERTIES POSITION_INDEPENDENT_CODE OFF)
