// The training job end to end: files, resume, refusal of mismatched runs,
// and the learning smoke test (2 UAVs, open field: success from ~0 to >= 80%).
#include "edgecloud/trainer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/files.hpp"
#include "rl/bundle.hpp"
#include "sim/scripted.hpp"
#include "sim/world.hpp"

namespace coadm::edgecloud {

using namespace coadm::rl;  // the learners, pools, items and configs the roles compose

namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / "coadm_train_test" / name;
  fs::remove_all(d);
  return d;
}

// The planner-free configuration (coadm), or with bc the one distilled from a
// planner (coadm-bc).
TrainRun smoke_run(const fs::path& out, bool bc = false) {
  TrainRun r;
  r.cfg = load_train_config(std::string(COADM_SOURCE_DIR) + "/configs/train/" +
                                (bc ? "coadm-bc-multirotor.yaml" : "coadm-multirotor.yaml"),
                            Preset::kSmoke);
  r.cfg.num_envs = 2;
  r.cfg.threads = 1;
  r.world = sim::resolve_world_config(r.cfg.airframe, r.cfg.scenario, 10);
  r.out_dir = out.string();
  r.progress = false;
  r.plots = false;
  // The bc config's expert planner (pico) lives in the planners library; the
  // scripted potential-field controller stands in for it here.
  if (bc) r.make_expert = [] { return std::make_unique<sim::PotentialFieldPolicy>(); };
  return r;
}

std::vector<std::string> lines(const fs::path& p) {
  std::istringstream in(read_file(p));
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

int64_t column_int(const std::string& row, int col) {
  std::istringstream in(row);
  std::string cell;
  for (int c = 0; c <= col; ++c) std::getline(in, cell, ',');
  return std::stoll(cell);
}

}  // namespace

TEST(Train, SmokeRunWritesEverythingAndResumes) {
  const fs::path out = fresh_dir("smoke");
  TrainRun run = smoke_run(out);
  const TrainSummary s = train(run);
  EXPECT_GE(s.env_steps, run.cfg.stepsize);
  EXPECT_GT(s.updates, 0);
  EXPECT_EQ(s.skipped, 0);
  for (const char* f : {"run.json", "train_log.csv", "eval.csv", "checkpoint.bin", "actor.pt", "actor_best.pt"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const ActorModel actor = ActorModel::load(out / "actor.pt");
  EXPECT_EQ(actor.airframe, "multirotor");
  // No planner in this training, and the file and run.json say so.
  EXPECT_EQ(run.cfg.expert, "none");
  EXPECT_EQ(actor.expert, "none");
  EXPECT_EQ(actor.method(), "coadm");
  {
    const nlohmann::json rj = nlohmann::json::parse(read_file(out / "run.json"));
    EXPECT_EQ(rj.at("method"), "coadm");
    EXPECT_EQ(rj.at("planner_in_training"), false);
    EXPECT_EQ(rj.at("behaviour_cloning"), false);
    EXPECT_EQ(rj.at("curriculum").at("obstacles_start"), run.cfg.curriculum_obstacles);
  }
  EXPECT_EQ(actor.version, static_cast<uint64_t>(s.updates));
  EXPECT_GT(actor.normalizer().count(), 0);
  // The configuration trains the prediction network: the actor file carries
  // it, and its input is the world's observation plus the 32-float embedding.
  ASSERT_TRUE(run.cfg.predictor);
  ASSERT_TRUE(actor.predictor.has_value());
  EXPECT_TRUE(actor.predictor->embedding);
  EXPECT_EQ(actor.shape().obs_dim, sim::World(run.world, 1).layout().size + run.cfg.predictor_lstm_hidden);
  EXPECT_EQ(actor.world_obs_dim(), sim::World(run.world, 1).layout().size);
  EXPECT_TRUE(Bundle::read(out / "checkpoint.bin", "checkpoint").has("predictor"));
  {
    const auto rows = lines(out / "train_log.csv");
    const auto header = rows.front(), last = rows.back();
    std::istringstream hs(header), rs(last);
    std::string h, c;
    int seen = 0;
    while (std::getline(hs, h, ',') && std::getline(rs, c, ',')) {
      if (h == "predictor_windows") {
        EXPECT_GT(std::stod(c), 0.0);
        ++seen;
      }
      if (h == "predictor_loss" || h == "predictor_cv_loss") {
        EXPECT_TRUE(std::isfinite(std::stod(c)) && std::stod(c) > 0.0) << h << " = " << c;
        ++seen;
      }
      // The allocation's size beside the local rewards' (the team surplus is split).
      if (h == "credit_spread" || h == "credit_local") {
        EXPECT_TRUE(std::isfinite(std::stod(c)) && std::stod(c) > 0.0) << h << " = " << c;
        ++seen;
      }
      if (h == "team_reward") {
        EXPECT_TRUE(std::isfinite(std::stod(c)) && std::stod(c) != 0.0) << h << " = " << c;
        ++seen;
      }
      if (h == "obstacles") {
        EXPECT_GE(std::stoi(c), 0);
        EXPECT_LE(std::stoi(c), 10);
        ++seen;
      }
    }
    EXPECT_EQ(seen, 7);
  }
  ASSERT_EQ(s.evals.size(), 1u);  // smoke: evaluation at the end only
  // The best validation actor so far: here the only one evaluated, the last.
  const ActorModel best = ActorModel::load(out / "actor_best.pt");
  EXPECT_EQ(best.version, actor.version);
  EXPECT_DOUBLE_EQ(best.info.at("validation").at("success_rate").get<double>(), s.evals[0].success_rate);

  // The same directory again without --resume is refused, nothing touched.
  const std::string ckpt_before = read_file(out / "checkpoint.bin");
  try {
    train(run);
    FAIL() << "a second run overwrote the first";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(out / "checkpoint.bin"), ckpt_before);

  // An eval.csv of an older version, before the max_edge_error column: the
  // resume carries its rows over by column name, nan where it had none.
  const auto eval_before = lines(out / "eval.csv");
  auto drop_column = [](const std::string& line, size_t k) {
    std::vector<std::string> c;
    std::istringstream is(line);
    for (std::string x; std::getline(is, x, ',');) c.push_back(x);
    c.erase(c.begin() + static_cast<long>(k));
    std::string r;
    for (size_t q = 0; q < c.size(); ++q) r += (q ? "," : "") + c[q];
    return r;
  };
  size_t edge_col = 0;
  {
    std::istringstream hs(eval_before.front());
    std::string h;
    while (std::getline(hs, h, ',') && h != "max_edge_error") ++edge_col;
  }
  {
    std::ofstream old(out / "eval.csv", std::ios::trunc);
    for (const auto& l : eval_before) old << drop_column(l, edge_col) << "\n";
  }

  // Resume: counters continue, the log keeps growing in env_steps.
  TrainRun more = run;
  more.resume = true;
  more.cfg.save_replay = true;  // the next checkpoint carries the pool
  more.cfg.stepsize = s.env_steps + 400;
  const TrainSummary s2 = train(more);
  EXPECT_GE(s2.env_steps, s.env_steps + 400);
  EXPECT_GT(s2.updates, s.updates);
  const auto log = lines(out / "train_log.csv");
  ASSERT_GE(log.size(), 3u);
  for (size_t i = 2; i < log.size(); ++i) {
    EXPECT_GE(column_int(log[i], 1), column_int(log[i - 1], 1)) << log[i];
  }
  const auto eval_after = lines(out / "eval.csv");
  ASSERT_EQ(eval_after.size(), 3u);  // header + one evaluation per session
  EXPECT_EQ(eval_after[0], eval_before[0]);
  EXPECT_EQ(drop_column(eval_after[1], edge_col), drop_column(eval_before[1], edge_col));
  {
    std::istringstream rs(eval_after[1]);
    std::string c;
    for (size_t k = 0; k <= edge_col; ++k) std::getline(rs, c, ',');
    EXPECT_EQ(c, "nan") << eval_after[1];
  }
  EXPECT_TRUE(Bundle::read(out / "checkpoint.bin", "checkpoint").has("replay"));
  // Resuming a checkpoint that carries the pool restores it (and goes on).
  TrainRun third = more;
  third.cfg.stepsize = s2.env_steps + 200;
  const TrainSummary s3 = train(third);
  EXPECT_GT(s3.updates, s2.updates);

  // A checkpoint of another world or airframe is refused with the reason.
  TrainRun fw = more;
  fw.world = sim::resolve_world_config("fixedwing", "forest", 10);
  try {
    train(fw);
    FAIL() << "fixed-wing run resumed a multi-rotor checkpoint";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("airframe"), std::string::npos) << e.what();
  }
  TrainRun no_predictor = more;
  apply_ablation(no_predictor.cfg, {"predictor"});
  no_predictor.cfg.expert = run.cfg.expert;
  try {
    train(no_predictor);
    FAIL() << "a run without the predictor resumed a checkpoint with one";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("obs_dim"), std::string::npos) << e.what();  // no embedding
  }
  TrainRun other_embedding = more;
  other_embedding.cfg.predictor_embedding = false;
  try {
    train(other_embedding);
    FAIL() << "a run with another predictor input resumed the checkpoint";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("obs_dim"), std::string::npos) << e.what();
  }
  TrainRun rays = more;
  rays.world.sensor.ring_rays = 8;
  try {
    train(rays);
    FAIL() << "a run with other sensors resumed the checkpoint";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("obs_dim"), std::string::npos) << e.what();
  }
  // A corrupted checkpoint is named.
  std::string bad = read_file(out / "checkpoint.bin");
  bad[bad.size() / 2] ^= 0x3c;
  write_text_atomic(out / "checkpoint.bin", bad);
  try {
    train(more);
    FAIL() << "a corrupted checkpoint loaded";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint.bin"), std::string::npos) << e.what();
  }
}

// actor_ema: the exponential average of the actor's weights is evaluated on
// the same validation episodes as the live actor, written beside it, kept in
// the checkpoint and averaged on after a resume.
// The learning-rate schedule reaches the learner's steps: with its factor at 0
// from the first update on, the actor stays the initial one however long it
// trains; the same runs with the rates untouched move it. run.json says so.
TEST(Train, TheLearningRateScheduleReachesTheLearner) {
  auto trained = [](const std::string& name, bool frozen, int64_t steps) {
    const fs::path out = fresh_dir(name);
    TrainRun run = smoke_run(out);
    run.cfg.stepsize = steps;
    if (frozen) {
      run.cfg.lr_decay_from = 0;
      run.cfg.lr_decay_steps = 1;
      run.cfg.lr_final_scale = 0.0;
    }
    const TrainSummary s = train(run);
    EXPECT_GT(s.updates, 0);
    const nlohmann::json lr = nlohmann::json::parse(read_file(out / "run.json")).at("learning_rates");
    EXPECT_EQ(lr.at("final_scale").get<double>(), frozen ? 0.0 : 1.0);
    EXPECT_EQ(lr.at("decay_steps").get<int64_t>(), frozen ? 1 : 0);
    EXPECT_DOUBLE_EQ(lr.at("actor").get<double>(), run.cfg.actor_learning_rate);
    return ActorModel::load(out / "actor.pt").parameters();
  };
  const std::vector<float> short_frozen = trained("lr-frozen-short", true, 400);
  EXPECT_EQ(trained("lr-frozen-long", true, 800), short_frozen);
  EXPECT_NE(trained("lr-free", false, 400), short_frozen);
}

TEST(Train, TheWeightAverageIsEvaluatedBesideTheLiveActorAndResumes) {
  const fs::path out = fresh_dir("ema");
  TrainRun run = smoke_run(out);
  run.cfg.actor_ema = 0.5;
  const TrainSummary s = train(run);
  ASSERT_EQ(s.evals.size(), 1u);
  ASSERT_EQ(s.ema_evals.size(), 1u);
  EXPECT_EQ(s.ema_evals[0].episodes, s.evals[0].episodes);
  ASSERT_TRUE(fs::exists(out / "actor_ema.pt"));
  const ActorModel live = ActorModel::load(out / "actor.pt"), avg = ActorModel::load(out / "actor_ema.pt");
  ASSERT_EQ(live.parameters().size(), avg.parameters().size());
  double diff = 0;
  for (size_t i = 0; i < live.parameters().size(); ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(live.parameters()[i] - avg.parameters()[i])));
  }
  EXPECT_GT(diff, 0.0) << "the average is a copy of the live weights";
  EXPECT_NE(avg.info.at("weights").get<std::string>().find("exponential average"), std::string::npos);
  EXPECT_EQ(avg.version, live.version);
  // eval.csv: the averaged actor's columns are filled (nan when it is off).
  {
    const auto rows = lines(out / "eval.csv");
    ASSERT_EQ(rows.size(), 2u);
    std::istringstream hs(rows[0]), rs(rows[1]);
    std::string h, c;
    int seen = 0;
    while (std::getline(hs, h, ',') && std::getline(rs, c, ',')) {
      if (h.rfind("ema_", 0) == 0) {
        EXPECT_TRUE(std::isfinite(std::stod(c))) << h << " = " << c;
        ++seen;
      }
      if (h == "ema_success_rate") {
        EXPECT_DOUBLE_EQ(std::stod(c), s.ema_evals[0].success_rate);
      }
    }
    EXPECT_EQ(seen, 4);
  }
  EXPECT_EQ(nlohmann::json::parse(read_file(out / "run.json")).at("actor_ema").get<double>(), 0.5);
  const Bundle ckpt = Bundle::read(out / "checkpoint.bin", "checkpoint");
  ASSERT_TRUE(ckpt.has("actor_ema"));
  EXPECT_EQ(ckpt.at("actor_ema", "test").size(), avg.parameters().size() * sizeof(float));

  // Resume: the average goes on from the checkpoint's (it moves again).
  TrainRun more = run;
  more.resume = true;
  more.cfg.stepsize = s.env_steps + 400;
  const TrainSummary s2 = train(more);
  ASSERT_EQ(s2.ema_evals.size(), 1u);
  const ActorModel avg2 = ActorModel::load(out / "actor_ema.pt");
  EXPECT_NE(avg2.parameters(), avg.parameters());
  EXPECT_GT(avg2.version, avg.version);

  // A checkpoint whose average does not fit the actor is refused by name.
  Bundle bad = Bundle::read(out / "checkpoint.bin", "checkpoint");
  bad.sections["actor_ema"] = std::string(12, '\0');
  bad.write(out / "checkpoint.bin");
  more.cfg.stepsize = s2.env_steps + 200;
  try {
    train(more);
    FAIL() << "an actor_ema of the wrong size loaded";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("actor_ema"), std::string::npos) << e.what();
  }
}

TEST(Train, ExpertLabelsDemonstrationsAndBehaviourCloningRun) {
  const fs::path out = fresh_dir("expert");
  TrainRun run = smoke_run(out, /*bc=*/true);
  ASSERT_NE(run.cfg.expert, "none");
  run.cfg.demo_steps = 200;
  run.cfg.bc_pretrain_updates = 5;
  run.cfg.stepsize = 1200;
  const TrainSummary s = train(run);
  EXPECT_GT(s.updates, 5);
  EXPECT_EQ(s.skipped, 0);
  // The log carries the behaviour-cloning loss and weight, finite and positive,
  // in the last row whose interval holds updates (a row written when none
  // happened since the one before, as the final row can be on a loaded
  // machine, holds NaN means).
  const auto rows = lines(out / "train_log.csv");
  ASSERT_GE(rows.size(), 2u);
  const std::string& header = rows.front();
  EXPECT_NE(header.find("bc_loss,bc_weight,local_loss,credit_spread,blowups,dropped_items"), std::string::npos);
  size_t with_updates = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    if (column_int(rows[i], 3) > (i > 1 ? column_int(rows[i - 1], 3) : 0)) with_updates = i;
  }
  ASSERT_GT(with_updates, 0u) << "no row with updates";
  std::istringstream hs(header), rs(rows[with_updates]);
  std::string h, c;
  int columns = 0;
  while (std::getline(hs, h, ',')) {
    ASSERT_TRUE(std::getline(rs, c, ',')) << "row shorter than the header at " << h;
    ++columns;
    if (h == "bc_loss" || h == "bc_weight" || h == "local_loss") {
      EXPECT_GT(std::stod(c), 0.0) << h << " = " << c;
    }
  }
  EXPECT_FALSE(std::getline(rs, c, ',')) << "row longer than the header";
  EXPECT_GT(columns, 20);
  // The actor learned from a planner: its file and run.json name it coadm-bc.
  const ActorModel actor = ActorModel::load(out / "actor.pt");
  EXPECT_EQ(actor.expert, run.cfg.expert);
  EXPECT_EQ(actor.method(), "coadm-bc");
  const nlohmann::json rj = nlohmann::json::parse(read_file(out / "run.json"));
  EXPECT_EQ(rj.at("method"), "coadm-bc");
  EXPECT_EQ(rj.at("planner_in_training"), true);
  EXPECT_EQ(rj.at("behaviour_cloning"), true);
}

// --ablate predictor: no prediction network anywhere, the actor reads the
// world's observation alone; with the predictor but no embedding the file
// still carries the predictor (its rewards shaped training) at the world's width.
TEST(Train, ThePredictorAblationAndTheEmbeddingSwitch) {
  for (const bool ablate : {true, false}) {
    const fs::path out = fresh_dir(ablate ? "no_predictor" : "no_embedding");
    TrainRun run = smoke_run(out);
    if (ablate) apply_ablation(run.cfg, {"predictor"});
    else run.cfg.predictor_embedding = false;
    const TrainSummary s = train(run);
    EXPECT_GT(s.updates, 0);
    const ActorModel actor = ActorModel::load(out / "actor.pt");
    EXPECT_EQ(actor.shape().obs_dim, sim::World(run.world, 1).layout().size);
    EXPECT_EQ(actor.predictor.has_value(), !ablate);
    if (!ablate) {
      EXPECT_FALSE(actor.predictor->embedding);
    }
    EXPECT_EQ(Bundle::read(out / "checkpoint.bin", "checkpoint").has("predictor"), !ablate);
    const std::string json = read_file(out / "run.json");
    EXPECT_NE(json.find(ablate ? "\"predictor\": false" : "\"predictor\": true"), std::string::npos) << json;
    if (ablate) continue;
    // Same input width, predictor dropped: the checkpoint names the difference.
    TrainRun resume = run;
    resume.resume = true;
    apply_ablation(resume.cfg, {"predictor"});
    try {
      train(resume);
      FAIL() << "a run without the predictor resumed a checkpoint with one";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find("predictor"), std::string::npos) << e.what();
    }
  }
}

TEST(Train, ACollectorFailureReachesTheTrainer) {
  TrainRun run = smoke_run(fresh_dir("collector_failure"), /*bc=*/true);
  run.make_expert = []() -> std::unique_ptr<sim::Policy> { throw UserError("the expert exploded"); };
  try {
    train(run);
    FAIL() << "a failing collector went unnoticed";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("the expert exploded"), std::string::npos) << e.what();
  }
  // An expert named in the config but no way to build it is refused up front.
  TrainRun bare = smoke_run(fresh_dir("no_expert"), /*bc=*/true);
  bare.make_expert = nullptr;
  EXPECT_THROW(train(bare), UserError);
}

TEST(Train, LearnsTheTinyOpenFieldTask) {
  // 2 multi-rotors, 12 m to the goal, 15 s episodes (tests/data/learn).
  const fs::path out = fresh_dir("tiny");
  TrainRun run;
  run.cfg = load_train_config(std::string(COADM_SOURCE_DIR) + "/tests/data/learn/tiny_train.yaml");
  run.cfg.stepsize = 160000;  // world decisions; about a minute here
  run.world = sim::resolve_world_config(run.cfg.airframe, run.cfg.scenario);
  run.out_dir = out.string();
  run.progress = false;
  run.plots = false;
  const TrainSummary s = train(run);
  ASSERT_GE(s.evals.size(), 3u);
  const EvalResult& first = s.evals.front();
  const EvalResult& last = s.evals.back();
  std::printf("first evaluation at %lld decisions: success %.2f; last at %lld: success %.2f, "
              "UAVs at goal %.2f, %lld updates, %.0f s\n",
              static_cast<long long>(first.env_steps), first.success_rate,
              static_cast<long long>(last.env_steps), last.success_rate, last.uav_done_rate,
              static_cast<long long>(s.updates), s.wall_s);
  EXPECT_LE(first.success_rate, 0.2);
  EXPECT_GE(last.success_rate, 0.8);
  EXPECT_EQ(s.skipped, 0);
}

}  // namespace coadm::edgecloud
