// A training checkpoint round-trips every part it holds and refuses a file
// made for another run, naming the difference.
#include "edgecloud/checkpoint.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "core/error.hpp"
#include "core/files.hpp"
#include "rl/bundle.hpp"
#include "rl/learn/learner.hpp"
#include "rl/normalizer.hpp"
#include "rl/replay/dual_replay.hpp"
#include "support/learner_batch.hpp"

namespace coadm::edgecloud {

namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("coadm_checkpoint_test_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

rl::LearnerConfig learner_config() {
  rl::LearnerConfig c;
  c.seed = 3;
  c.threads = 1;
  return c;
}

// One run's parts: a learner, normalizers, a pool and a weight average.
struct RunParts {
  rl::SequenceLayout L = testing::small_layout();
  std::unique_ptr<rl::Learner> learner = rl::make_learner(learner_config(), L);
  rl::RunningNormalizer obs{static_cast<size_t>(L.obs_dim)}, state{static_cast<size_t>(L.state_dim)};
  rl::DualReplay replay{rl::ReplayConfig{}, L.size(), L.key_dim(), 5};
  std::vector<float> ema;

  CheckpointParts parts() {
    CheckpointParts p;
    p.layout = L;
    p.airframe = "multirotor";
    p.obs_norm = &obs;
    p.state_norm = &state;
    p.learner = learner.get();
    p.replay = &replay;
    p.actor_ema = &ema;
    return p;
  }
};

}  // namespace

TEST(Checkpoint, RoundTripsEveryPart) {
  const fs::path dir = temp_dir();
  RunParts a;
  testing::LearnerBatch batch(a.L);
  a.learner->update(batch.batch, batch.w, batch.on, batch.sn, batch.td);
  a.obs.update(std::vector<float>(static_cast<size_t>(a.L.obs_dim) * 2, 1.5f));
  const std::vector<float> key(a.L.key_dim(), 0.25f);
  for (int k = 0; k < 3; ++k) a.replay.insert(std::span<const float>(batch.batch).first(a.L.size()), key, k == 1);
  a.ema = testing::actor_params(*a.learner);
  CheckpointParts saved = a.parts();
  saved.counters.env_steps = 1234;
  saved.counters.evals = 2;
  saved.counters.best_success = 0.5;
  saved.counters.wall_s = 7.5;
  save_checkpoint(dir / "checkpoint.bin", saved);

  RunParts b;  // a fresh run of the same shape
  ASSERT_NE(b.learner->module_checksums(), a.learner->module_checksums());
  CheckpointParts into = b.parts();
  const RunCounters c = load_checkpoint(dir / "checkpoint.bin", into);
  EXPECT_EQ(c.env_steps, 1234);
  EXPECT_EQ(c.evals, 2);
  EXPECT_DOUBLE_EQ(c.best_success, 0.5);
  EXPECT_DOUBLE_EQ(c.wall_s, 7.5);
  EXPECT_EQ(b.learner->module_checksums(), a.learner->module_checksums());
  EXPECT_EQ(b.obs.mean(), a.obs.mean());
  EXPECT_EQ(b.replay.size(), 3u);
  EXPECT_EQ(b.ema, a.ema);

  // Without a pool or an average the file leaves them out.
  CheckpointParts lean = a.parts();
  lean.replay = nullptr;
  lean.actor_ema = nullptr;
  save_checkpoint(dir / "lean.bin", lean);
  const rl::Bundle bundle = rl::Bundle::read(dir / "lean.bin", "checkpoint");
  EXPECT_FALSE(bundle.has("replay"));
  EXPECT_FALSE(bundle.has("actor_ema"));
  EXPECT_TRUE(bundle.has("learner"));
  fs::remove_all(dir);
}

TEST(Checkpoint, RefusesAnotherRunsFileByName) {
  const fs::path dir = temp_dir();
  RunParts a;
  save_checkpoint(dir / "checkpoint.bin", a.parts());
  auto refusal = [&](CheckpointParts p) -> std::string {
    try {
      load_checkpoint(dir / "checkpoint.bin", p);
    } catch (const UserError& e) {
      return e.what();
    }
    return "";
  };
  RunParts b;
  CheckpointParts other_airframe = b.parts();
  other_airframe.airframe = "fixedwing";
  EXPECT_NE(refusal(other_airframe).find("airframe"), std::string::npos);
  CheckpointParts other_sequences = b.parts();
  other_sequences.layout.length = 8;
  EXPECT_NE(refusal(other_sequences).find("sequence_length"), std::string::npos);

  // Counters that cannot be a run's are refused, not trusted.
  rl::Bundle bad = rl::Bundle::read(dir / "checkpoint.bin", "checkpoint");
  nlohmann::json meta = nlohmann::json::parse(bad.sections["meta"]);
  meta["counters"]["env_steps"] = -5;
  bad.sections["meta"] = meta.dump();
  bad.write(dir / "checkpoint.bin");
  const std::string why = refusal(b.parts());
  EXPECT_NE(why.find("counters out of range"), std::string::npos) << why;
  EXPECT_NE(why.find("checkpoint.bin"), std::string::npos) << why;

  // A file that is not a checkpoint.
  write_text_atomic(dir / "checkpoint.bin", "not a bundle");
  EXPECT_NE(refusal(b.parts()).find("checkpoint.bin"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace coadm::edgecloud
