# The learners (libtorch: COADM's multi-agent SAC with a QMIX mixer, the
# baselines) behind one torch-free interface; the training job that drives
# them lives with the roles (src/edgecloud). Reuses the torch precompiled
# header of rl/nets.
coadm_add_library(rl_learn
  SOURCES torch_common.cpp learner.cpp baseline_math.cpp value_learner.cpp deterministic_learner.cpp
  DEPS coadm_rl_nets coadm_rl fmt::fmt)
target_precompile_headers(coadm_rl_learn REUSE_FROM coadm_rl_nets)
# Not linked into the Python module; its flags match the executables sharing its header (cmake/coadm.cmake).
set_target_properties(coadm_rl_learn PROPERTIES POSITION_INDEPENDENT_CODE OFF)
