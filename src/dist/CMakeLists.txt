# The split of training across roles (DESIGN.md section 6): the edge's
# collector (vectorized worlds, batched actor and predictor inference,
# sequences) and the experience/policy transports between edge and cloud
# (in-process now). Torch-free; the types stay in namespace coadm::rl.
coadm_add_library(dist
  SOURCES transport.cpp collector.cpp
  DEPS coadm_rl coadm_sim Threads::Threads fmt::fmt)
