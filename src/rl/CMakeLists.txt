# Learner. For now only the training configuration (no libtorch yet); the
# networks, replay and algorithms join this folder with the learner issue.
coadm_add_library(rl
  SOURCES train_config.cpp
  DEPS coadm_sim)
