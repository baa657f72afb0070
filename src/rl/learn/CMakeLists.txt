# The learner (libtorch, multi-agent SAC with a QMIX mixer) and the training
# job (collector thread + learner, logs, evaluation, checkpoints). Reuses the
# torch precompiled header of rl/nets.
coadm_add_library(rl_learn
  SOURCES torch_common.cpp learner.cpp baseline_math.cpp value_learner.cpp deterministic_learner.cpp trainer.cpp
  DEPS coadm_rl_nets coadm_dist coadm_rl coadm_metrics fmt::fmt)
target_precompile_headers(coadm_rl_learn REUSE_FROM coadm_rl_nets)
