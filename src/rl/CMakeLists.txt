# Learner, torch-free part: training configuration, observation normalizer
# and the dual prioritized experience pool (rl/replay). The libtorch networks
# are their own library in rl/nets; the algorithms join with the learner issue.
coadm_add_library(rl
  SOURCES train_config.cpp normalizer.cpp replay/sum_tree.cpp replay/dual_replay.cpp
  DEPS coadm_sim Threads::Threads nlohmann_json::nlohmann_json fmt::fmt)
