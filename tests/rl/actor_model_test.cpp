// The deployed actor: file round trip (identical actions), errors on bad
// files, the sim::Policy wrapper's checks, the GRU against a scalar reference,
// value semantics (copies and moves outlive their source), batches equal to
// one row at a time, no allocation per decision.
#include "rl/actor_model.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <utility>

#include "core/error.hpp"
#include "core/files.hpp"
#include "rl/predict/record.hpp"
#include "sim/config.hpp"
#include "sim/rollout.hpp"
#include "sim/world.hpp"

namespace coadm::rl {

namespace {

ActorModel random_model(const ActorShape& s, uint64_t seed) {
  ActorModel m(s);
  Rng rng(seed);
  std::vector<float> p(s.parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.1);
  m.set_parameters(p);
  std::vector<float> obs(static_cast<size_t>(50 * s.obs_dim));
  for (float& x : obs) x = static_cast<float>(rng.normal(1.0, 3.0));
  m.normalizer().update(obs);
  m.airframe = "multirotor";
  return m;
}

std::filesystem::path tmp(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / "coadm_actor_model_test";
  std::filesystem::create_directories(d);
  return d / name;
}

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// Three recurrent decisions of B rows (agents b % n) from fixed inputs: the
// hidden states, means and log-stds of every step, concatenated.
std::vector<float> run_steps(const ActorModel& m, int B) {
  const ActorShape& s = m.shape();
  Rng rng(77);
  std::vector<float> obs(static_cast<size_t>(B * s.obs_dim)), h(static_cast<size_t>(B * s.hidden), 0.0f),
      mean(static_cast<size_t>(B * s.action_dim)), ls(mean.size()), out;
  std::vector<int> ids(static_cast<size_t>(B));
  for (int b = 0; b < B; ++b) ids[static_cast<size_t>(b)] = b % s.n_agents;
  for (int step = 0; step < 3; ++step) {
    for (float& x : obs) x = static_cast<float>(rng.normal(1.0, 3.0));
    m.forward(obs, ids, h, mean, ls);
    out.insert(out.end(), h.begin(), h.end());
    out.insert(out.end(), mean.begin(), mean.end());
    out.insert(out.end(), ls.begin(), ls.end());
  }
  return out;
}

bool bitwise_equal(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Overwrites the model's weights (only: the normalizer is a plain member).
void scramble(ActorModel& m) {
  std::vector<float> p(m.shape().parameter_count(), 3.0f);
  m.set_parameters(p);
}

// The allocation count replaces glibc's malloc, which a sanitizer's own
// allocator must not have taken over (scripts/sanitize.sh).
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define COADM_COUNT_MALLOCS 1
#endif

#ifdef COADM_COUNT_MALLOCS
// Counts malloc calls of this test binary (operator new, Eigen and the C
// library all come through here).
std::atomic<bool> g_count_mallocs{false};
std::atomic<long> g_mallocs{0};
#endif

}  // namespace
}  // namespace coadm::rl

#ifdef COADM_COUNT_MALLOCS
extern "C" void* __libc_malloc(size_t n);
extern "C" void* malloc(size_t n) noexcept {
  if (coadm::rl::g_count_mallocs.load(std::memory_order_relaxed)) coadm::rl::g_mallocs.fetch_add(1);
  return __libc_malloc(n);
}
#endif

namespace coadm::rl {

TEST(ActorModel, MatchesScalarReferenceOfTheGruCell) {
  const ActorShape s{3, 2, 4, 4};
  ActorModel m = random_model(s, 1);
  const std::vector<float>& p = m.parameters();
  std::vector<float> obs = {0.3f, -1.0f, 2.0f}, h = {0.1f, -0.2f, 0.3f, 0.0f}, mean(4), ls(4);
  std::vector<float> z(3);
  m.normalizer().normalize(obs, z);
  const int in = 5, H = 4;
  std::vector<float> x(H), href = h;
  const float* w_in = p.data();
  const float* b_in = w_in + H * in;
  const float* w_ih = b_in + H;
  const float* w_hh = w_ih + 3 * H * H;
  const float* b_ih = w_hh + 3 * H * H;
  const float* b_hh = b_ih + 3 * H;
  const float* w_out = b_hh + 3 * H;
  const float* b_out = w_out + 8 * H;
  const std::vector<float> input = {z[0], z[1], z[2], 0.0f, 1.0f};  // agent 1
  for (int k = 0; k < H; ++k) {
    float a = b_in[k];
    for (int j = 0; j < in; ++j) a += w_in[k * in + j] * input[static_cast<size_t>(j)];
    x[static_cast<size_t>(k)] = std::max(0.0f, a);
  }
  auto gate = [&](const float* w, const float* b, int row, const std::vector<float>& v) {
    float a = b[row];
    for (int j = 0; j < H; ++j) a += w[row * H + j] * v[static_cast<size_t>(j)];
    return a;
  };
  for (int k = 0; k < H; ++k) {
    const float r = sigmoid(gate(w_ih, b_ih, k, x) + gate(w_hh, b_hh, k, h));
    const float u = sigmoid(gate(w_ih, b_ih, H + k, x) + gate(w_hh, b_hh, H + k, h));
    const float c = std::tanh(gate(w_ih, b_ih, 2 * H + k, x) + r * gate(w_hh, b_hh, 2 * H + k, h));
    href[static_cast<size_t>(k)] = (1 - u) * c + u * h[static_cast<size_t>(k)];
  }
  const int id = 1;
  m.forward(obs, std::span<const int>(&id, 1), h, mean, ls);
  for (int k = 0; k < H; ++k) EXPECT_NEAR(h[static_cast<size_t>(k)], href[static_cast<size_t>(k)], 1e-5);
  for (int a = 0; a < 4; ++a) {
    float y = b_out[a], yl = b_out[4 + a];
    for (int j = 0; j < H; ++j) {
      y += w_out[a * H + j] * href[static_cast<size_t>(j)];
      yl += w_out[(4 + a) * H + j] * href[static_cast<size_t>(j)];
    }
    EXPECT_NEAR(mean[static_cast<size_t>(a)], y, 1e-5);
    EXPECT_NEAR(ls[static_cast<size_t>(a)], std::clamp(yl, -5.0f, 2.0f), 1e-5);
  }
}

TEST(ActorModel, FileRoundTripGivesIdenticalActions) {
  const sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 10);
  sim::World world(w, 3);
  const ActorShape s{world.layout().size, 7, 16, 4};
  ActorModel m = random_model(s, 2);
  m.info = {{"note", "test"}};
  m.save(tmp("a.pt"));
  const ActorModel back = ActorModel::load(tmp("a.pt"));
  EXPECT_EQ(back.shape(), s);
  EXPECT_EQ(back.info["note"], "test");
  // Fly the same episode with both: every action bitwise equal.
  std::vector<std::vector<float>> actions[2];
  int k = 0;
  for (const ActorModel* model : std::initializer_list<const ActorModel*>{&m, &back}) {
    world.reset(11);
    ActorPolicy pol(*model);
    pol.configure(world.policy_spec());
    sim::rollout(world, pol, 30, [&](const sim::World& wn) { actions[k].push_back(wn.state().action); });
    ++k;
  }
  ASSERT_EQ(actions[0].size(), actions[1].size());
  ASSERT_GT(actions[0].size(), 0u);
  EXPECT_EQ(actions[0], actions[1]);
}

// An actor trained with the prediction network carries it in its file; the
// policy computes the embedding itself, and the reloaded file decides the
// same, bit for bit. A predictor section of the wrong size is refused.
TEST(ActorModel, ThePredictorTravelsInTheActorFile) {
  const sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 10);
  sim::World world(w, 3);
  predict::PredictorShape ps = predict::predictor_shape(w, 4);
  ps.gcn_hidden = ps.lstm_hidden = 8;
  ActorModel m = random_model(ActorShape{world.layout().size + 8, 7, 16, 4}, 4);
  m.predictor = ActorPredictor{predict::PredictorModel(ps), predict::graph_scale(w), true};
  Rng rng(6);
  std::vector<float> p(ps.parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.3);
  m.predictor->model.set_parameters(p);
  m.save(tmp("pred.pt"));
  const ActorModel back = ActorModel::load(tmp("pred.pt"));
  ASSERT_TRUE(back.predictor.has_value());
  EXPECT_EQ(back.predictor->model.shape(), ps);
  EXPECT_EQ(back.predictor->model.parameters(), p);
  EXPECT_DOUBLE_EQ(back.predictor->scale.position_m, m.predictor->scale.position_m);
  EXPECT_EQ(back.world_obs_dim(), world.layout().size);
  std::vector<std::vector<float>> actions[3];
  ActorModel blind = m;  // the same actor with a zeroed embedding input would decide otherwise
  blind.predictor->model.set_parameters(std::vector<float>(p.size(), 0.0f));
  int k = 0;
  for (const ActorModel* model : std::initializer_list<const ActorModel*>{&m, &back, &blind}) {
    world.reset(11);
    ActorPolicy pol(*model);
    pol.configure(world.policy_spec());
    sim::rollout(world, pol, 20, [&](const sim::World& wn) { actions[k].push_back(wn.state().action); });
    ++k;
  }
  ASSERT_GT(actions[0].size(), 5u);
  EXPECT_EQ(actions[0], actions[1]);
  EXPECT_NE(actions[0], actions[2]);
  // A file whose predictor weights do not fit its meta.
  Bundle b = m.to_bundle();
  // The file is written section by section, the same bytes as serialize().
  b.write(tmp("streamed.pt"));
  EXPECT_EQ(read_file(tmp("streamed.pt")), b.serialize());
  b.sections["predictor"].resize(b.sections["predictor"].size() - 4);
  try {
    ActorModel::from_bundle(b, "short.pt");
    FAIL() << "a short predictor loaded";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("predictor weights"), std::string::npos) << e.what();
  }
}

TEST(ActorModel, BadFilesAreRejectedWithTheirName) {
  const ActorShape s{6, 2, 4, 4};
  ActorModel m = random_model(s, 3);
  m.save(tmp("good.pt"));
  const std::string bytes = read_file(tmp("good.pt"));
  auto expect_error = [&](const std::string& name, const std::string& content, const std::string& what) {
    write_text_atomic(tmp(name), content);
    try {
      ActorModel::load(tmp(name));
      FAIL() << name << " loaded";
    } catch (const UserError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  expect_error("foreign.pt", "PK\x03\x04 a zip file", "not a COADM file");
  expect_error("truncated.pt", bytes.substr(0, bytes.size() - 10), "truncated");
  std::string flipped = bytes;
  flipped[bytes.size() - 20] ^= 0x55;
  expect_error("flipped.pt", flipped, "corrupted");
  EXPECT_THROW(ActorModel::load(tmp("missing.pt")), UserError);
}

TEST(ActorModel, PolicyRefusesOtherWorlds) {
  const sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 10);
  sim::World world(w, 3);
  ActorModel m = random_model(ActorShape{world.layout().size + 1, 7, 8, 4}, 4);
  ActorPolicy wrong_obs(m);
  EXPECT_THROW(wrong_obs.configure(world.policy_spec()), UserError);
  ActorModel fw = random_model(ActorShape{world.layout().size, 7, 8, 4}, 4);
  fw.airframe = "fixedwing";
  ActorPolicy wrong_airframe(fw);
  EXPECT_THROW(wrong_airframe.configure(world.policy_spec()), UserError);
  fw.save(tmp("fw.pt"));
  EXPECT_THROW(load_actor_policy(tmp("fw.pt").string(), sim::AirframeType::kMultirotor), UserError);
  EXPECT_NO_THROW(load_actor_policy(tmp("fw.pt").string(), sim::AirframeType::kFixedWing));
}

// The file records how the actor was trained, and the method names it: coadm
// takes only an actor with no planner in its training, coadm-bc only one
// distilled from a planner; a file that does not say is neither.
TEST(ActorModel, MethodFollowsTheRecordedExpert) {
  const auto refusal = [](const std::string& path, const std::string& method) -> std::string {
    try {
      load_actor_policy(path, sim::AirframeType::kMultirotor, method);
      return "";
    } catch (const UserError& e) {
      return e.what();
    }
  };
  ActorModel m = random_model(ActorShape{20, 7, 8, 4}, 5);
  m.airframe = "multirotor";
  m.expert = "none";
  m.save(tmp("free.pt"));
  EXPECT_EQ(ActorModel::load(tmp("free.pt")).expert, "none");
  EXPECT_EQ(ActorModel::load(tmp("free.pt")).method(), "coadm");
  EXPECT_EQ(refusal(tmp("free.pt").string(), "coadm"), "");
  EXPECT_NE(refusal(tmp("free.pt").string(), "coadm-bc").find("trained with no planner"), std::string::npos);
  m.expert = "pico";
  m.save(tmp("bc.pt"));
  EXPECT_EQ(ActorModel::load(tmp("bc.pt")).method(), "coadm-bc");
  EXPECT_EQ(refusal(tmp("bc.pt").string(), "coadm-bc"), "");
  const std::string as_coadm = refusal(tmp("bc.pt").string(), "coadm");
  EXPECT_NE(as_coadm.find("pico planner"), std::string::npos) << as_coadm;
  EXPECT_NE(as_coadm.find("--method coadm-bc"), std::string::npos) << as_coadm;
  EXPECT_EQ(load_actor_policy(tmp("bc.pt").string(), sim::AirframeType::kMultirotor, "coadm-bc")->name(),
            "coadm-bc");
  // A file from before the field: the bundle's meta without "expert".
  Bundle b = Bundle::read(tmp("bc.pt"), "actor");
  nlohmann::json meta = nlohmann::json::parse(b.sections.at("meta"));
  meta.erase("expert");
  b.sections["meta"] = meta.dump();
  b.write(tmp("old.pt"));
  EXPECT_EQ(ActorModel::load(tmp("old.pt")).expert, "");
  EXPECT_NE(refusal(tmp("old.pt").string(), "coadm").find("does not record"), std::string::npos);
  EXPECT_NE(refusal(tmp("old.pt").string(), "coadm-bc").find("does not record"), std::string::npos);
  // Another algorithm's actor is refused by both.
  m.algo = "matd3";
  m.expert = "none";
  m.save(tmp("matd3.pt"));
  EXPECT_NE(refusal(tmp("matd3.pt").string(), "coadm-bc").find("trained by matd3"), std::string::npos);
}

TEST(ActorModel, CopiesAndMovesOutliveTheirSource) {
  const ActorShape s{9, 3, 16, 4};
  // Every source is built in place (random_model is deterministic), so it
  // owns the storage its weights live in.
  auto fresh = [&] { return std::make_unique<ActorModel>(random_model(s, 21)); };
  const std::vector<float> want = run_steps(*fresh(), 5);

  // Copy-construct, then change and destroy the source.
  auto src = fresh();
  ActorModel copied(*src);
  scramble(*src);
  EXPECT_FALSE(bitwise_equal(run_steps(*src, 5), want));
  src.reset();
  EXPECT_TRUE(bitwise_equal(run_steps(copied, 5), want));

  // Move-construct; the moved-from source gets other weights, then goes.
  src = fresh();
  ActorModel moved(std::move(*src));
  *src = random_model(s, 22);
  src.reset();
  EXPECT_TRUE(bitwise_equal(run_steps(moved, 5), want));

  // Copy-assign over a model of other weights.
  src = fresh();
  ActorModel assigned = random_model(s, 23);
  assigned = *src;
  scramble(*src);
  src.reset();
  EXPECT_TRUE(bitwise_equal(run_steps(assigned, 5), want));

  // Move-assign.
  src = fresh();
  ActorModel move_assigned = random_model(s, 24);
  move_assigned = std::move(*src);
  *src = random_model(s, 25);
  src.reset();
  EXPECT_TRUE(bitwise_equal(run_steps(move_assigned, 5), want));

  // Copies are independent both ways: new weights in a copy are its own.
  const auto original = fresh();
  ActorModel changed(*original);
  scramble(changed);
  EXPECT_FALSE(bitwise_equal(run_steps(changed, 5), want));
  EXPECT_TRUE(bitwise_equal(run_steps(*original, 5), want));
  // Through the sim::Policy wrapper, which holds its model by value.
  auto policy = std::make_unique<ActorPolicy>(ActorModel(*original));
  EXPECT_EQ(policy->recurrent_size(), 16);
  // Meta fields travel with the copies.
  EXPECT_EQ(copied.airframe, "multirotor");
  EXPECT_EQ(assigned.normalizer().count(), original->normalizer().count());
}

TEST(ActorModel, BatchGivesTheDecisionsOfOneUavAtATime) {
  // Every row sums its inputs in the same order whatever the batch size: the
  // collector's batch of 8 worlds x 7 UAVs and the evaluation's one UAV per
  // call give bitwise equal actions. Odd sizes exercise the partial tiles.
  const ActorShape s{13, 7, 20, 4};
  const ActorModel m = random_model(s, 31);
  for (int B : {1, 2, 3, 5, 7, 56}) {
    Rng rng(static_cast<uint64_t>(B));
    std::vector<float> obs(static_cast<size_t>(B * s.obs_dim)), h(static_cast<size_t>(B * s.hidden));
    for (float& x : obs) x = static_cast<float>(rng.normal(1.0, 3.0));
    for (float& x : h) x = static_cast<float>(rng.normal(0.0, 0.3));
    std::vector<int> ids(static_cast<size_t>(B));
    for (int b = 0; b < B; ++b) ids[static_cast<size_t>(b)] = (3 * b + 1) % s.n_agents;
    std::vector<float> hb = h, mean(static_cast<size_t>(B * 4)), ls(mean.size());
    m.forward(obs, ids, hb, mean, ls);
    for (int b = 0; b < B; ++b) {
      const size_t ub = static_cast<size_t>(b);
      std::vector<float> h1(h.begin() + static_cast<std::ptrdiff_t>(ub * 20),
                            h.begin() + static_cast<std::ptrdiff_t>((ub + 1) * 20)),
          m1(4), l1(4);
      m.forward(std::span<const float>(obs).subspan(ub * 13, 13), std::span<const int>(&ids[ub], 1), h1, m1, l1);
      EXPECT_EQ(std::memcmp(h1.data(), hb.data() + ub * 20, 20 * sizeof(float)), 0) << B << " " << b;
      EXPECT_EQ(std::memcmp(m1.data(), mean.data() + ub * 4, 4 * sizeof(float)), 0) << B << " " << b;
      EXPECT_EQ(std::memcmp(l1.data(), ls.data() + ub * 4, 4 * sizeof(float)), 0) << B << " " << b;
    }
  }
}

TEST(ActorModel, EveryVectorKernelGivesTheSameBits) {
  // SSE and AVX2 multiply and add lane by lane in the same order (no fused
  // multiply-add): bitwise equal decisions on any x86-64.
  const std::string chosen = ActorModel::kernel();
  const std::vector<std::string> ks = ActorModel::kernels();
  ASSERT_FALSE(ks.empty());
  EXPECT_EQ(ks.back(), "portable");
  EXPECT_EQ(ks.front(), chosen);  // the widest this CPU runs is the default
  EXPECT_FALSE(ActorModel::use_kernel("no-such-kernel"));
  EXPECT_EQ(ActorModel::kernel(), chosen);
  // Sizes off the tile widths too (hidden 20, 11 inputs, 8 outputs).
  for (const ActorShape& s : {ActorShape{9, 2, 20, 4}, ActorShape{93, 7, 128, 4}}) {
    const ActorModel m = random_model(s, 51);
    for (int B : {1, 2, 3, 4, 7, 56}) {
      std::vector<std::vector<float>> out;
      for (const std::string& k : ks) {
        ASSERT_TRUE(ActorModel::use_kernel(k));
        EXPECT_EQ(ActorModel::kernel(), k);
        out.push_back(run_steps(m, B));
      }
      for (size_t k = 1; k < out.size(); ++k) {
        EXPECT_TRUE(bitwise_equal(out[k], out[0])) << ks[k] << " vs " << ks[0] << ", B = " << B;
      }
    }
  }
  ASSERT_TRUE(ActorModel::use_kernel(chosen));
}

TEST(ActorModel, DecisionsAllocateNothingOnceSized) {
#ifndef COADM_COUNT_MALLOCS
  GTEST_SKIP() << "counts allocations through glibc's malloc (not under a sanitizer)";
#else
  const sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 10);
  sim::World world(w, 3);
  // The deployed size: full observation, 7 UAVs, GRU 128.
  const ActorModel m = random_model(ActorShape{world.layout().size, 7, 128, 4}, 41);
  for (int B : {7, 1, 56}) {
    std::vector<float> obs(static_cast<size_t>(B * world.layout().size), 0.5f),
        h(static_cast<size_t>(B * 128), 0.0f), act(static_cast<size_t>(B * 4));
    std::vector<int> ids(static_cast<size_t>(B));
    for (int b = 0; b < B; ++b) ids[static_cast<size_t>(b)] = b % 7;
    m.act(obs, ids, h, act, nullptr);  // sizes the scratch
    g_mallocs = 0;
    g_count_mallocs = true;
    for (int k = 0; k < 5; ++k) m.act(obs, ids, h, act, nullptr);
    g_count_mallocs = false;
    EXPECT_EQ(g_mallocs.load(), 0) << "B = " << B;
  }
  // The counter does count.
  g_mallocs = 0;
  g_count_mallocs = true;
  void* volatile probe = std::malloc(1000);
  g_count_mallocs = false;
  std::free(probe);
  EXPECT_EQ(g_mallocs.load(), 1);
#endif
}

}  // namespace coadm::rl

namespace coadm::rl {

// Every actor shipped in models/ loads, and its folder's name says how it
// was trained: coadm-* learned with no planner (expert none), coadm-bc-*
// from one; the airframe in the name is the file's, and the planner-free
// actors carry their prediction network.
TEST(ShippedActors, NamesSayHowTheyWereTrained) {
  namespace fs = std::filesystem;
  int seen = 0;
  for (const auto& e : fs::directory_iterator(COADM_SOURCE_DIR "/models")) {
    if (!e.is_directory() || !fs::exists(e.path() / "actor.pt")) continue;
    const std::string name = e.path().filename().string();
    SCOPED_TRACE(name);
    const ActorModel a = ActorModel::load((e.path() / "actor.pt").string());
    EXPECT_TRUE(fs::exists(e.path() / "run.json"));
    const bool bc = name.rfind("coadm-bc-", 0) == 0;
    ASSERT_TRUE(bc || name.rfind("coadm-", 0) == 0);
    EXPECT_EQ(a.method(), bc ? "coadm-bc" : "coadm");
    EXPECT_EQ(a.expert == "none", !bc);
    EXPECT_NE(name.find(a.airframe), std::string::npos);
    if (!bc) {
      EXPECT_TRUE(a.predictor.has_value());
    }
    ++seen;
  }
  EXPECT_GE(seen, 4);
}

}  // namespace coadm::rl
