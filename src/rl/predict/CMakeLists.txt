# The prediction network's libtorch twin (training); its graphs and Eigen
# inference are torch-free and live in coadm_rl. Reuses the torch
# precompiled header of rl/nets.
coadm_add_library(rl_predict
  SOURCES predictor_net.cpp
  DEPS coadm_rl ${TORCH_LIBRARIES})
target_precompile_headers(coadm_rl_predict REUSE_FROM coadm_rl_nets)
