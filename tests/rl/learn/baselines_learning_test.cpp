// Learning smoke tests of the four learned baselines on the tiny open field
// (2 multi-rotors, 12 m to the goal, 15 s episodes; tests/data/learn/tiny_*.yaml):
// from no success at the first validation evaluation to at least 80% within
// the budget (world decisions sized to run in about a minute here), and the
// best actor file, loaded through the evaluation registry's path, flies
// those validation episodes as well again. CTest runs each algorithm as its
// own test (rl_learn_baselines_learning_test_<algo>).
// Each budget leaves room after the first success on seeds 1-3 here (QMIX and
// MATD3 first succeeded at 80-160k and 176-192k decisions): a learner
// reaching 80% only at its budget's last evaluation fails on another CPU,
// whose float kernels perturb training as a seed change does.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "rl/actor_model.hpp"
#include "edgecloud/trainer.hpp"
#include "sim/world.hpp"

namespace coadm::rl {

using edgecloud::EvalResult;  // the baselines learn through the training job
using edgecloud::TrainRun;
using edgecloud::TrainSummary;
using edgecloud::evaluate_actor;
using edgecloud::train;

namespace fs = std::filesystem;

namespace {

void learns_the_tiny_task(const std::string& algo, int64_t steps) {
  const fs::path out = fs::temp_directory_path() / "coadm_baselines_learning_test" / algo;
  fs::remove_all(out);
  TrainRun run;
  run.cfg = load_train_config(std::string(COADM_SOURCE_DIR) + "/tests/data/learn/tiny_" + algo + ".yaml");
  ASSERT_EQ(run.cfg.algo, algo);
  run.cfg.stepsize = steps;
  run.world = sim::resolve_world_config(run.cfg.airframe, run.cfg.scenario);
  run.out_dir = out.string();
  run.progress = false;
  run.plots = false;
  const TrainSummary s = train(run);
  ASSERT_GE(s.evals.size(), 3u);
  const EvalResult& first = s.evals.front();
  const EvalResult* best = &first;
  for (const EvalResult& e : s.evals) {
    if (e.success_rate > best->success_rate) best = &e;
  }
  std::printf("%s: first evaluation at %lld decisions: success %.2f; best at %lld: %.2f; last %.2f; "
              "%lld updates, %.0f s\n",
              algo.c_str(), static_cast<long long>(first.env_steps), first.success_rate,
              static_cast<long long>(best->env_steps), best->success_rate, s.evals.back().success_rate,
              static_cast<long long>(s.updates), s.wall_s);
  EXPECT_LE(first.success_rate, 0.2);
  EXPECT_GE(best->success_rate, 0.8);
  EXPECT_EQ(s.skipped, 0);
  // The best actor file is this algorithm's and flies as well again; the
  // evaluation registry refuses it under another method name.
  const ActorModel model = ActorModel::load(out / "actor_best.pt");
  EXPECT_EQ(model.algo, algo);
  EXPECT_EQ(model.shape().q_actions > 0, is_value_based(algo));
  const EvalResult again = evaluate_actor(model, run.world, run.cfg.eval_episodes, 1000001);
  EXPECT_DOUBLE_EQ(again.success_rate, best->success_rate);
  EXPECT_NO_THROW(load_actor_policy((out / "actor_best.pt").string(), run.world.airframe.type, algo));
  EXPECT_THROW(load_actor_policy((out / "actor_best.pt").string(), run.world.airframe.type, "coadm"), UserError);
}

}  // namespace

TEST(BaselinesLearn, Qmix) { learns_the_tiny_task("qmix", 240000); }
TEST(BaselinesLearn, Ma2d3qn) { learns_the_tiny_task("ma2d3qn", 160000); }
TEST(BaselinesLearn, Matd3) { learns_the_tiny_task("matd3", 320000); }
TEST(BaselinesLearn, Maddpg) { learns_the_tiny_task("maddpg", 200000); }

}  // namespace coadm::rl
