#include "rl/train_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "sim/config.hpp"

namespace coadm::rl {

// Every training file the repository ships (method recipes, lever and tuning
// arms) loads on both airframes and names a world that resolves.
TEST(TrainConfig, EveryRepositoryTrainFileLoadsWithItsWorld) {
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(COADM_SOURCE_DIR "/configs/train")) {
    if (e.path().extension() != ".yaml") continue;
    for (const char* uav : {"", "multirotor", "fixedwing"}) {
      SCOPED_TRACE(e.path().string() + " --uav " + uav);
      const TrainConfig c = load_train_config(e.path().string(), Preset::kDemo, uav);
      const sim::WorldConfig w = sim::resolve_world_config(c.airframe, c.scenario, 20);
      if (*uav) {
        EXPECT_EQ(sim::to_string(w.airframe.type), std::string(uav));
      }
    }
    ++files;
  }
  EXPECT_GE(files, 25);
}

// One recipe per method: --uav picks the airframe and its block; the
// per-airframe names the shipped actors were trained under are the recipe on
// that airframe.
TEST(TrainConfig, OneRecipeServesBothAirframes) {
  const std::string dir = std::string(COADM_SOURCE_DIR) + "/configs/train/";
  for (const std::string recipe : {"coadm", "coadm-bc"}) {
    for (const std::string uav : {"multirotor", "fixedwing"}) {
      SCOPED_TRACE(recipe + " " + uav);
      const TrainConfig picked = load_train_config(dir + recipe + ".yaml", Preset::kDemo, uav);
      const TrainConfig named = load_train_config(dir + recipe + "-" + uav + ".yaml", Preset::kDemo);
      EXPECT_TRUE(std::filesystem::equivalent(picked.airframe, dir + "../airframes/" + uav + ".yaml"));
      EXPECT_EQ(picked.airframe, named.airframe);
      EXPECT_EQ(picked.scenario, named.scenario);
      EXPECT_EQ(picked.expert, named.expert);
      EXPECT_EQ(picked.safety_buffer, named.safety_buffer);
      EXPECT_DOUBLE_EQ(picked.network_noise, named.network_noise);
    }
  }
  // The file's airframe is the default; the blocks differ where the airframes do.
  const TrainConfig mr = load_train_config(dir + "coadm.yaml");
  const TrainConfig fw = load_train_config(dir + "coadm.yaml", Preset::kPaper, "fixedwing");
  EXPECT_NE(mr.airframe.find("multirotor"), std::string::npos);
  EXPECT_NE(mr.scenario, fw.scenario);
  EXPECT_EQ(mr.n_step, fw.n_step);
}

TEST(TrainConfig, BasesAndAirframeBlocksLayer) {
  const auto dir = std::filesystem::temp_directory_path() / "coadm_train_layers";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "arms");
  std::ofstream(dir / "base.yaml") << "algo: coadm\nseed: 4\nn_step: 3\nairframe: multirotor\n"
                                      "per_airframe:\n  multirotor: {scenario: forest, seed: 5}\n"
                                      "  fixedwing: {scenario: mine}\n";
  std::ofstream(dir / "arms" / "arm.yaml") << "base: ../base.yaml\nn_step: 1\n"
                                              "per_airframe:\n  fixedwing: {seed: 9}\n";
  const std::string arm = (dir / "arms" / "arm.yaml").string();
  const TrainConfig mr = load_train_config(arm);
  EXPECT_EQ(mr.n_step, 1);            // the file over its base
  EXPECT_EQ(mr.seed, 5u);             // the airframe's block over the file
  EXPECT_EQ(mr.scenario, "forest");
  EXPECT_EQ(mr.airframe, "multirotor");
  const TrainConfig fw = load_train_config(arm, Preset::kPaper, "fixedwing");
  EXPECT_EQ(fw.seed, 9u);             // the arm's block merged into the base's
  EXPECT_EQ(fw.scenario, "mine");     // the base's block kept
  EXPECT_EQ(fw.airframe, "fixedwing");
  // A file's own key overrides its base's block too (the arm changes the
  // world its base picks per airframe).
  std::ofstream(dir / "arms" / "world.yaml") << "base: ../base.yaml\nscenario: ruins\n";
  EXPECT_EQ(load_train_config((dir / "arms" / "world.yaml").string()).scenario, "ruins");
  EXPECT_EQ(load_train_config((dir / "arms" / "world.yaml").string(), Preset::kPaper, "fixedwing").scenario, "ruins");
  // A chain of four: each file's keys over all it builds on.
  std::ofstream(dir / "arms" / "one.yaml") << "base: world.yaml\nseed: 11\n";
  std::ofstream(dir / "arms" / "two.yaml") << "base: one.yaml\nscenario: open\n";
  const TrainConfig two = load_train_config((dir / "arms" / "two.yaml").string());
  EXPECT_EQ(two.scenario, "open");
  EXPECT_EQ(two.seed, 11u);
  EXPECT_EQ(two.n_step, 3);
  auto refusal = [](const std::string& file, const std::string& uav = "") -> std::string {
    try {
      load_train_config(file, Preset::kPaper, uav);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  std::ofstream(dir / "cycle.yaml") << "base: cycle.yaml\n";
  EXPECT_NE(refusal((dir / "cycle.yaml").string()).find("base cycle"), std::string::npos);
  std::ofstream(dir / "type.yaml") << "per_airframe:\n  helicopter: {seed: 1}\n";
  EXPECT_NE(refusal((dir / "type.yaml").string()).find("per_airframe.helicopter"), std::string::npos);
  std::ofstream(dir / "typo.yaml") << "per_airframe:\n  multirotor: {sead: 1}\n";
  EXPECT_NE(refusal((dir / "typo.yaml").string()).find("sead"), std::string::npos);
  std::ofstream(dir / "mixed.yaml") << "per_airframe:\n  multirotor: {airframe: " << COADM_SOURCE_DIR
                                     << "/configs/airframes/fixedwing.yaml}\n";
  EXPECT_NE(refusal((dir / "mixed.yaml").string()).find("another type"), std::string::npos);
  std::ofstream(dir / "missing.yaml") << "base: nowhere.yaml\n";
  EXPECT_NE(refusal((dir / "missing.yaml").string()).find("nowhere.yaml"), std::string::npos);
  EXPECT_NE(refusal(arm, "glider").find("glider"), std::string::npos);
  // Values of another kind where the layering needs a name (found by the
  // config fuzz target: yaml-cpp's conversion error escaped the loader).
  for (const char* text : {"base: [a, b]\n", "airframe: {x: 1}\n", "? [k]\n: 1\n",
                           "per_airframe:\n  multirotor: {airframe: [1]}\n"}) {
    std::ofstream(dir / "kind.yaml") << text;
    const std::string why = refusal((dir / "kind.yaml").string());
    EXPECT_NE(why.find("kind.yaml"), std::string::npos) << text << why;
  }

  // What a run's identity hashes: the file as loaded. A base's value changes
  // it, a comment does not, and the airframe picked does.
  const std::string before = resolved_train_yaml(arm);
  EXPECT_NE(before, resolved_train_yaml(arm, "fixedwing"));
  std::ofstream(dir / "base.yaml", std::ios::app) << "# a comment\n";
  EXPECT_EQ(resolved_train_yaml(arm), before);
  std::ofstream(dir / "base.yaml", std::ios::app) << "gamma: 0.9\n";
  EXPECT_NE(resolved_train_yaml(arm), before);
  std::filesystem::remove_all(dir);
}

TEST(TrainConfig, RepositoryFilesCarryTable4) {
  // The paper-faithful files carry Table 4 as it is; the planner-free COADM
  // files (coadm-*) and the ones distilled from PICO (coadm-bc-*) differ in
  // the exploration noise only (their other levers are not in the table).
  for (const std::string file : {"coadm-paper", "coadm", "coadm-bc"}) {
   for (const std::string uav : {"multirotor", "fixedwing"}) {
    const std::string f = std::string(COADM_SOURCE_DIR) + "/configs/train/" + file + ".yaml";
    const TrainConfig c = load_train_config(f, Preset::kPaper, uav);
    const bool paper = file == "coadm-paper";
    const bool bc = file == "coadm-bc";
    SCOPED_TRACE(f + " --uav " + uav);
    EXPECT_DOUBLE_EQ(c.actor_learning_rate, 3e-4);
    EXPECT_DOUBLE_EQ(c.critic_learning_rate, 3e-4);
    EXPECT_DOUBLE_EQ(c.alpha_learning_rate, 3e-4);
    EXPECT_EQ(c.agent_num, 7);
    // Table 4's pools, but for the planner-free files' lever (200,000 decisions each).
    const bool planner_free = !paper && !bc;
    EXPECT_EQ(c.safety_buffer, planner_free ? 200000 : 50000);
    EXPECT_EQ(c.danger_buffer, planner_free ? 200000 : 50000);
    EXPECT_DOUBLE_EQ(c.network_noise, paper ? 0.8 : bc ? 0.1 : 0.3);
    EXPECT_EQ(c.policy_sampling, !bc);
    // Only the coadm-bc files have a planner in their training, and they say so.
    EXPECT_EQ(c.expert == "none", !bc);
    EXPECT_EQ(method_name(c), bc ? "coadm-bc" : "coadm");
    EXPECT_EQ(c.bc_weight > 0 || c.bc_pretrain_updates > 0 || c.demo_steps > 0, bc);
    EXPECT_EQ(c.rnn_hidden_dim, 128);
    EXPECT_EQ(c.qmix_hidden_dim, 128);
    EXPECT_DOUBLE_EQ(c.gamma, 0.99);
    EXPECT_DOUBLE_EQ(c.entropy, 0.2);
    EXPECT_EQ(c.episodes, 60000);
    EXPECT_DOUBLE_EQ(c.net_update_rate, 0.001);
    EXPECT_EQ(c.stepsize, 3000000);
    EXPECT_DOUBLE_EQ(c.simulation_stepsize, 0.01);
    // The referenced world files exist and are consistent with it.
    EXPECT_TRUE(std::filesystem::exists(c.airframe)) << c.airframe;
    EXPECT_TRUE(std::filesystem::exists(c.scenario)) << c.scenario;
    const sim::WorldConfig w = sim::load_world_config(c.scenario, sim::load_airframe(c.airframe));
    EXPECT_EQ(sim::to_string(w.airframe.type), uav);
    EXPECT_NO_THROW(validate(c, w));
   }
  }
}

TEST(TrainConfig, TheBaselineFilesCarryTable4WhereItAppliesAndNothingOfCoadm) {
  for (const std::string algo : {"qmix", "ma2d3qn", "matd3", "maddpg"}) {
   for (const std::string uav : {"multirotor", "fixedwing"}) {
    SCOPED_TRACE(algo + "-" + uav);
    const std::string f = std::string(COADM_SOURCE_DIR) + "/configs/train/" + algo + ".yaml";
    EXPECT_TRUE(std::filesystem::equivalent(default_train_config(algo), f));
    const TrainConfig c = load_train_config(f, Preset::kPaper, uav);
    const TrainConfig coadm = load_train_config(default_train_config("coadm"), Preset::kPaper, uav);
    // The levers of the planner-free COADM that are not its own parts, shared:
    // the world and its reward, the curriculum, n-step targets, the length
    // of the exploration schedule.
    EXPECT_TRUE(std::filesystem::equivalent(c.scenario, coadm.scenario));
    EXPECT_TRUE(std::filesystem::equivalent(c.airframe, coadm.airframe));
    EXPECT_EQ(c.curriculum_obstacles, coadm.curriculum_obstacles);
    EXPECT_EQ(c.curriculum_steps, coadm.curriculum_steps);
    EXPECT_EQ(c.n_step, coadm.n_step);
    EXPECT_EQ(c.team_reward, coadm.team_reward);
    EXPECT_EQ(is_value_based(algo) ? c.epsilon_decay_steps : c.noise_decay_steps, coadm.noise_decay_steps);
    EXPECT_EQ(c.algo, algo);
    EXPECT_DOUBLE_EQ(c.actor_learning_rate, 3e-4);
    // Table 4's rates, but for MA2D3QN's Q-networks: 1e-3 won its tuning on
    // validation seeds (docs/results/baselines-tuning; the other ties kept Table 4).
    EXPECT_DOUBLE_EQ(c.critic_learning_rate, algo == "ma2d3qn" ? 1e-3 : 3e-4);
    EXPECT_EQ(c.agent_num, 7);
    // The pool's size is a shared lever: the one pool holds as many decisions as COADM's two.
    EXPECT_EQ(c.safety_buffer, coadm.safety_buffer + coadm.danger_buffer);
    EXPECT_EQ(c.rnn_hidden_dim, 128);
    EXPECT_EQ(c.qmix_hidden_dim, 128);
    EXPECT_DOUBLE_EQ(c.gamma, 0.99);
    EXPECT_DOUBLE_EQ(c.net_update_rate, 0.001);
    // The same budget and collection as COADM's configuration.
    EXPECT_EQ(c.episodes, coadm.episodes);
    EXPECT_EQ(c.stepsize, coadm.stepsize);
    EXPECT_EQ(c.batch_size, coadm.batch_size);
    EXPECT_EQ(c.num_envs, coadm.num_envs);
    EXPECT_EQ(c.sequence_length, coadm.sequence_length);
    EXPECT_EQ(c.eval_every, coadm.eval_every);
    // The same model choice: validation episodes, the weight-averaged actor beside the live one.
    EXPECT_EQ(c.eval_episodes, coadm.eval_episodes);
    EXPECT_DOUBLE_EQ(c.actor_ema, coadm.actor_ema);
    EXPECT_GT(c.actor_ema, 0.0);
    // None of COADM's parts.
    EXPECT_FALSE(c.predictor);
    EXPECT_FALSE(c.dual_pool);
    EXPECT_EQ(c.expert, "none");
    EXPECT_EQ(c.prioritized_replay, algo == "ma2d3qn");
    EXPECT_EQ(c.network_noise > 0, !is_value_based(algo));
    const sim::WorldConfig w = sim::resolve_world_config(c.airframe, c.scenario);
    EXPECT_NO_THROW(validate(c, w));
   }
  }
  EXPECT_THROW(default_train_config("dqn"), UserError);
}

TEST(TrainConfig, TheAlgorithmAndWhatItCannotTrainWithAreChecked) {
  const auto p = std::filesystem::temp_directory_path() / "coadm_train_algo.yaml";
  std::ofstream(p) << "algo: dqn\n";
  try {
    load_train_config(p.string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'algo' = 'dqn'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("maddpg"), std::string::npos) << e.what();
  }
  const sim::WorldConfig w = sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  auto refusal = [&](TrainConfig t) -> std::string {
    t.source = "t.yaml";
    try {
      validate(t, w);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  TrainConfig t;
  t.algo = "qmix";
  t.network_noise = 0.1;
  EXPECT_NE(refusal(t).find("key 'network_noise'"), std::string::npos);
  t.network_noise = 0;
  EXPECT_EQ(refusal(t), "");
  t.predictor = true;
  EXPECT_NE(refusal(t).find("key 'predictor'"), std::string::npos);
  t.predictor = false;
  t.expert = "pico";
  EXPECT_NE(refusal(t).find("key 'expert'"), std::string::npos);
  t.algo = "coadm";
  EXPECT_EQ(refusal(t), "");
  t.n_step = t.sequence_length + 1;  // the n-step targets stay inside a sequence
  EXPECT_NE(refusal(t).find("key 'n_step'"), std::string::npos) << refusal(t);
  t.n_step = t.sequence_length;
  EXPECT_EQ(refusal(t), "");
}

TEST(TrainConfig, PresetsShrinkTheBudget) {
  const std::string f = std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml";
  const TrainConfig demo = load_train_config(f, Preset::kDemo);
  const TrainConfig smoke = load_train_config(f, Preset::kSmoke);
  EXPECT_DOUBLE_EQ(demo.max_minutes, 10.0);  // the demo is a ten-minute run
  EXPECT_LT(smoke.stepsize, 3000000);
  EXPECT_LE(smoke.demo_steps, smoke.stepsize);
  // A file's evaluation period survives the demo preset (it is not a budget),
  // and so do its pools (only the smoke preset shrinks them).
  const TrainConfig lever = load_train_config(
      std::string(COADM_SOURCE_DIR) + "/configs/train/levers/mr-base.yaml", Preset::kDemo);
  EXPECT_EQ(lever.eval_every, 50000);
  EXPECT_EQ(lever.safety_buffer, 20000);
  EXPECT_EQ(demo.safety_buffer, 200000);
  EXPECT_EQ(demo.danger_buffer, 200000);
  EXPECT_LT(smoke.safety_buffer, 200000);
  EXPECT_EQ(preset_from_string("smoke"), Preset::kSmoke);
  EXPECT_THROW(preset_from_string("huge"), UserError);
}

// The learning-rate schedule: 1 until lr_decay_from, linear to
// lr_final_scale over lr_decay_steps, held after; off without decay steps.
TEST(TrainConfig, LearningRateScheduleHoldsThenFallsLinearly) {
  const auto p = std::filesystem::temp_directory_path() / "coadm_train_lr.yaml";
  std::ofstream(p) << "lr_decay_from: 1000000\nlr_decay_steps: 400000\nlr_final_scale: 0.2\n";
  const TrainConfig c = load_train_config(p.string());
  EXPECT_EQ(c.lr_decay_from, 1000000);
  EXPECT_EQ(c.lr_decay_steps, 400000);
  EXPECT_DOUBLE_EQ(c.lr_final_scale, 0.2);
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(c, 0), 1.0);
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(c, 1000000), 1.0);
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(c, 1100000), 0.8);
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(c, 1200000), 0.6);
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(c, 1400000), 0.2);
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(c, 9000000), 0.2);
  TrainConfig off = c;
  off.lr_decay_steps = 0;
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(off, 9000000), 1.0);
  EXPECT_DOUBLE_EQ(learning_rate_scale_at(TrainConfig{}, 9000000), 1.0);
  std::filesystem::remove(p);
}

TEST(TrainConfig, ErrorsNameKeyAndValue) {
  const auto p = std::filesystem::temp_directory_path() / "coadm_train_bad.yaml";
  auto error = [&](const std::string& text) -> std::string {
    std::ofstream(p) << text;
    try {
      load_train_config(p.string());
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("gamma: 1.5\n").find("key 'gamma' = '1.5'"), std::string::npos);
  EXPECT_NE(error("rnn_hiden_dim: 64\n").find("key 'rnn_hiden_dim' = '64': unknown key"),
            std::string::npos);
  EXPECT_NE(error("entropy: 0\n").find("key 'entropy' = '0': must be positive"), std::string::npos);
  EXPECT_NE(error("expert: pico\nexpert_share: 1.5\n").find("key 'expert_share' = '1.5'"),
            std::string::npos);
  EXPECT_NE(error("expert_share: 0.2\n").find("need an expert planner"), std::string::npos);
  EXPECT_NE(error("predictor_reward: later\n").find("key 'predictor_reward' = 'later'"), std::string::npos);
  EXPECT_NE(error("predictor_window: 0\n").find("key 'predictor_window' = '0'"), std::string::npos);
  EXPECT_NE(error("predictor_reward_blend: 2\n").find("key 'predictor_reward_blend' = '2'"), std::string::npos);
  EXPECT_NE(error("lr_final_scale: 1.5\n").find("key 'lr_final_scale' = '1.5'"), std::string::npos);
  EXPECT_NE(error("lr_decay_steps: -5\n").find("key 'lr_decay_steps' = '-5'"), std::string::npos);
  TrainConfig t;
  t.agent_num = 5;
  t.source = "t.yaml";
  try {
    validate(t, sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'agent_num' = '5'"), std::string::npos) << e.what();
  }
}

}  // namespace coadm::rl

namespace coadm::rl {

// The recipe's levers as --ablate parts: each one is the lever arm section 14
// of docs/results/planner-free.md trained from its own YAML.
TEST(TrainConfig, LeverPartsAreTheLeverArms) {
  const std::string dir = std::string(COADM_SOURCE_DIR) + "/configs/train/";
  const TrainConfig recipe = load_train_config(dir + "coadm.yaml", Preset::kDemo);
  for (const auto& [part, arm] : std::vector<std::pair<std::string, std::string>>{
           {"curriculum", "mr-no-curriculum"}, {"noise-schedule", "mr-noise-table4"}, {"team-mean", "mr-team-sum"}}) {
    SCOPED_TRACE(part);
    TrainConfig c = recipe;
    apply_ablation(c, {part});
    const TrainConfig a = load_train_config(dir + "levers/" + arm + ".yaml", Preset::kDemo);
    EXPECT_EQ(c.curriculum_steps, a.curriculum_steps);
    EXPECT_EQ(c.curriculum_obstacles, a.curriculum_obstacles);
    EXPECT_DOUBLE_EQ(c.network_noise, a.network_noise);
    EXPECT_EQ(c.noise_decay_steps, a.noise_decay_steps);
    EXPECT_EQ(c.team_reward, a.team_reward);
    EXPECT_EQ(c.n_step, a.n_step);
    EXPECT_EQ(c.scenario, a.scenario);
    EXPECT_EQ(c.ablated, std::vector<std::string>{part});
  }
  TrainConfig c = recipe;
  ASSERT_GT(c.n_step, 1);
  ASSERT_GT(c.actor_ema, 0.0);
  apply_ablation(c, {"n-step", "weight-average"});
  EXPECT_EQ(c.n_step, 1);
  EXPECT_EQ(c.actor_ema, 0.0);
  // The experiment's default stays the paper's three parts.
  EXPECT_EQ(paper_parts(), (std::vector<std::string>{"predictor", "credit", "dual-pool"}));
  EXPECT_EQ(ablation_parts().size(), paper_parts().size() + lever_parts().size());
}

TEST(TrainConfig, AblationTurnsThePartsOffAndNamesUnknownOnes) {
  TrainConfig c;
  ASSERT_GT(c.credit_weight, 0.0);
  ASSERT_TRUE(c.dual_pool);
  apply_ablation(c, {"credit"});
  EXPECT_EQ(c.credit_weight, 0.0);
  EXPECT_TRUE(c.dual_pool);
  c.safety_buffer = 200000;
  c.danger_buffer = 150000;
  apply_ablation(c, {"dual-pool"});
  EXPECT_FALSE(c.dual_pool);
  // One pool with the two pools' memory: the arm isolates the split, not the size.
  EXPECT_EQ(c.safety_buffer, 350000);
  c.predictor = true;
  apply_ablation(c, {"predictor"});
  EXPECT_FALSE(c.predictor);
  EXPECT_EQ(c.ablated, (std::vector<std::string>{"credit", "dual-pool", "predictor"}));
  // The full configurations train the prediction network; the ablation removes it.
  const TrainConfig full = load_train_config(
      std::string(COADM_SOURCE_DIR) + "/configs/train/coadm-multirotor.yaml", Preset::kDemo);
  EXPECT_TRUE(full.predictor);
  EXPECT_EQ(full.predictor_reward, "predicted");
  TrainConfig d;
  try {
    apply_ablation(d, {"bogus"});
    FAIL() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("'bogus'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("credit, dual-pool"), std::string::npos) << e.what();
  }
  TrainConfig twice;
  EXPECT_THROW(apply_ablation(twice, {"credit", "credit"}), UserError);
}

}  // namespace coadm::rl
