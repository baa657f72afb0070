# Learner, torch-free part: training configuration, observation normalizer,
# the dual prioritized experience pool (rl/replay), training sequences, the
# discrete action table, the deployed actor (Eigen inference, actor file
# format), the hybrid credit
# allocation (rl/credit); the prediction network's graphs and its Eigen
# inference (rl/predict). libtorch stays in rl/nets, rl/predict
# (predictor_net) and rl/learn; the collector and transports are in src/edgecloud.
coadm_add_library(rl
  SOURCES train_config.cpp normalizer.cpp replay/sum_tree.cpp replay/dual_replay.cpp
          bundle.cpp discrete_actions.cpp actor_model.cpp sequence.cpp
          credit/credit.cpp predict/graph.cpp predict/predictor_model.cpp
          predict/record.cpp predict/predicted_reward.cpp
  DEPS coadm_sim Threads::Threads nlohmann_json::nlohmann_json fmt::fmt)
# default_train_config looks for configs/train in the source tree too.
target_compile_definitions(coadm_rl PRIVATE COADM_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
