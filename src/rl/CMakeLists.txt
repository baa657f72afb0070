# Learner. So far: the training configuration and the dual prioritized
# experience pool (rl/replay); the networks and algorithms (libtorch) join
# this folder with the learner issue.
coadm_add_library(rl
  SOURCES train_config.cpp replay/sum_tree.cpp replay/dual_replay.cpp
  DEPS coadm_sim Threads::Threads)
