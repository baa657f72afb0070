# libtorch networks of the learner, kept in their own library so that only
# these translation units include torch (with a precompiled header).
coadm_add_library(rl_nets
  SOURCES nets.cpp
  DEPS coadm_rl ${TORCH_LIBRARIES})
target_precompile_headers(coadm_rl_nets PRIVATE torch_pch.hpp)
