// The onboard module through its C interface (include/coadm/onboard.h):
// the same actions and recurrent state, bit for bit, as ActorPolicy (the
// harness's path) over flown decisions, for a Gaussian, a Q-head and an
// embedding actor; reset; every error a code and a message with nothing
// changed; distinct handles on distinct threads; no allocation per decision;
// the header compiled as C (onboard_c_api.c); the library torch-free and
// exporting only the C functions.
#include "coadm/onboard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/files.hpp"
#include "core/rng.hpp"
#include "rl/actor_model.hpp"
#include "rl/discrete_actions.hpp"
#include "rl/predict/graph.hpp"
#include "rl/predict/record.hpp"
#include "sim/config.hpp"
#include "sim/world.hpp"

// onboard_c_api.c, compiled as C99.
extern "C" int coadm_onboard_c_fly(const char* path, int agent, int steps, float obs_value,
                                   float* action_out);

namespace coadm {

namespace {

// The allocation count replaces glibc's malloc, which a sanitizer's own
// allocator must not have taken over (scripts/sanitize.sh).
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define COADM_COUNT_MALLOCS 1
#endif

#ifdef COADM_COUNT_MALLOCS
// Counts malloc calls of this process: the test binary's and the library's
// (operator new, Eigen and the C library all come through here).
std::atomic<bool> g_count_mallocs{false};
std::atomic<long> g_mallocs{0};
#endif

}  // namespace
}  // namespace coadm

#ifdef COADM_COUNT_MALLOCS
extern "C" void* __libc_malloc(size_t n);
extern "C" void* malloc(size_t n) noexcept {
  if (coadm::g_count_mallocs.load(std::memory_order_relaxed)) coadm::g_mallocs.fetch_add(1);
  return __libc_malloc(n);
}
#endif

namespace coadm {

namespace {

namespace fs = std::filesystem;

using Module = std::unique_ptr<coadm_onboard, decltype(&coadm_onboard_close)>;

fs::path tmp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / "coadm_onboard_test";
  fs::create_directories(d);
  return d / name;
}

Module open_module(const fs::path& path) {
  coadm_onboard* m = nullptr;
  char err[512];
  const int rc = coadm_onboard_open(path.c_str(), &m, err, sizeof err);
  EXPECT_EQ(rc, COADM_ONBOARD_OK) << err;
  return Module(m, &coadm_onboard_close);
}

coadm_onboard_info info_of(const Module& m) {
  coadm_onboard_info i{};
  EXPECT_EQ(coadm_onboard_get_info(m.get(), &i), COADM_ONBOARD_OK);
  return i;
}

// A random actor with a fitted normalizer (weights of `scale`: 0.1 keeps the
// GRU from saturating; a Q head needs larger ones for its greedy row to move).
rl::ActorModel random_model(const rl::ActorShape& s, uint64_t seed, double scale = 0.1) {
  rl::ActorModel m(s);
  Rng rng(seed);
  std::vector<float> p(s.parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * scale);
  m.set_parameters(p);
  std::vector<float> obs(static_cast<size_t>(50 * s.obs_dim));
  for (float& x : obs) x = static_cast<float>(rng.normal(1.0, 3.0));
  m.normalizer().update(obs);
  m.airframe = "multirotor";
  return m;
}

sim::WorldConfig tiny_world() {
  return sim::resolve_world_config("multirotor",
                                   std::string(COADM_SOURCE_DIR) + "/configs/scenarios/tiny.yaml");
}

bool same_bits(std::span<const float> a, std::span<const float> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Flies the tiny world (3 UAVs) for `decisions` with ActorPolicy and, beside
// it, one module per UAV on the same observations; every action and GRU
// state must be the same bits. The world flies the reference's actions.
// Returns the number of UAV decisions compared.
int fly_beside_actor_policy(const rl::ActorModel& model, const fs::path& file, int decisions) {
  model.save(file);
  sim::World world(tiny_world(), 5);
  world.reset(21);
  const int n = world.n_uav();
  rl::ActorPolicy reference(model);
  reference.configure(world.policy_spec());
  const int H = reference.recurrent_size();

  std::vector<Module> modules;
  for (int i = 0; i < n; ++i) modules.push_back(open_module(file));
  const coadm_onboard_info info = info_of(modules[0]);
  EXPECT_EQ(info.obs_dim, world.layout().size);
  EXPECT_EQ(info.hidden, H);
  const bool graph = info.embedding_dim > 0;
  std::vector<std::vector<float>> ref_h(static_cast<size_t>(n),
                                        std::vector<float>(static_cast<size_t>(H))),
      state(static_cast<size_t>(n), std::vector<float>(static_cast<size_t>(info.state_size), 9.0f));
  // Embedding actors: each UAV builds its own graph frames from its own view.
  std::vector<rl::predict::GraphBuilder> builders;
  rl::predict::GraphFrame frame;
  for (int i = 0; i < n; ++i) {
    const size_t u = static_cast<size_t>(i);
    reference.reset(i, ref_h[u]);
    EXPECT_EQ(coadm_onboard_reset(modules[u].get(), state[u].data(), state[u].size()),
              COADM_ONBOARD_OK);
    if (graph) builders.emplace_back(model.predictor->model.shape().graph, model.predictor->scale);
  }

  std::vector<float> actions(static_cast<size_t>(n * 4), 0.0f);
  int compared = 0, moved = 0;
  std::array<float, 4> first{};
  for (int d = 0; d < decisions && !world.episode_over(); ++d) {
    for (int i = 0; i < n; ++i) {
      const size_t u = static_cast<size_t>(i);
      std::span<float> a(actions.data() + u * 4, 4);
      if (world.state().status[u] != sim::UavStatus::kFlying) {
        std::fill(a.begin(), a.end(), 0.0f);
        continue;
      }
      const sim::Observation obs = world.observation(i);
      reference.act(obs, ref_h[u], a);
      std::array<float, 4> mine{};
      int rc = 0;
      if (graph) {
        builders[u].build(obs.view, frame);
        const coadm_onboard_graph_frame f{frame.x.data(),   frame.x.size(),    frame.adj.data(),
                                          frame.adj.size(), frame.mask.data(), frame.mask.size()};
        rc = coadm_onboard_decide_graph(modules[u].get(), i, obs.features.data(),
                                        obs.features.size(), &f, state[u].data(), state[u].size(),
                                        mine.data(), mine.size());
      } else {
        rc = coadm_onboard_decide(modules[u].get(), i, obs.features.data(), obs.features.size(),
                                  state[u].data(), state[u].size(), mine.data(), mine.size());
      }
      EXPECT_EQ(rc, COADM_ONBOARD_OK) << coadm_onboard_last_error(modules[u].get());
      EXPECT_TRUE(same_bits(mine, a)) << "decision " << d << " UAV " << i;
      EXPECT_TRUE(
          same_bits(std::span<const float>(state[u]).first(static_cast<size_t>(H)), ref_h[u]))
          << "decision " << d << " UAV " << i;
      if (d == 0 && i == 0) first = mine;
      if (mine != first) ++moved;
      ++compared;
    }
    world.step(actions);
  }
  EXPECT_GT(moved, 0) << "every decision gave the same action: the test compares nothing";
  return compared;
}

}  // namespace

TEST(Onboard, GaussianActorDecidesAsActorPolicyBitForBit) {
  const sim::World world(tiny_world(), 1);
  const rl::ActorModel m = random_model(rl::ActorShape{world.layout().size, 3, 16, 4}, 2);
  EXPECT_GE(fly_beside_actor_policy(m, tmp("gauss.pt"), 30), 60);
  const Module mod = open_module(tmp("gauss.pt"));
  const coadm_onboard_info i = info_of(mod);
  EXPECT_EQ(i.action_dim, COADM_ONBOARD_ACTION_DIM);
  EXPECT_EQ(i.state_size, 16);
  EXPECT_EQ(i.n_agents, 3);
  EXPECT_EQ(i.q_actions, 0);
  EXPECT_EQ(i.embedding_dim, 0);
  EXPECT_EQ(i.graph_nodes, 0);
  EXPECT_STREQ(i.airframe, "multirotor");
  EXPECT_STREQ(i.algo, "coadm");
}

TEST(Onboard, QHeadActorDecidesTheGreedyRowAsActorPolicy) {
  const sim::World world(tiny_world(), 1);
  rl::ActorModel m =
      random_model(rl::ActorShape{world.layout().size, 3, 16, 4, rl::kDiscreteActions}, 3, 0.5);
  m.algo = "qmix";
  EXPECT_GE(fly_beside_actor_policy(m, tmp("q.pt"), 30), 60);
  const coadm_onboard_info i = info_of(open_module(tmp("q.pt")));
  EXPECT_EQ(i.q_actions, rl::kDiscreteActions);
  EXPECT_STREQ(i.algo, "qmix");
}

// An actor fed the prediction network's embedding: the module keeps the
// window of frames in the state and decides as ActorPolicy with its own
// GraphHistory; the plain entry point refuses it (and the graph one refuses
// a plain actor).
TEST(Onboard, EmbeddingActorDecidesFromGraphFramesAsActorPolicy) {
  const sim::WorldConfig w = tiny_world();
  const sim::World world(w, 1);
  rl::predict::PredictorShape ps = rl::predict::predictor_shape(w, 4);
  ps.gcn_hidden = ps.lstm_hidden = 8;
  rl::ActorModel m = random_model(rl::ActorShape{world.layout().size + 8, 3, 16, 4}, 4);
  m.predictor =
      rl::ActorPredictor{rl::predict::PredictorModel(ps), rl::predict::graph_scale(w), true};
  Rng rng(6);
  std::vector<float> p(ps.parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.3);
  m.predictor->model.set_parameters(p);
  // More decisions than the window of 4: the window shifts.
  EXPECT_GE(fly_beside_actor_policy(m, tmp("embedding.pt"), 12), 30);

  const Module mod = open_module(tmp("embedding.pt"));
  const coadm_onboard_info i = info_of(mod);
  const int N = ps.graph.nodes(), T = ps.graph.window, F = rl::predict::NodeFeature::kSize;
  EXPECT_EQ(i.embedding_dim, 8);
  EXPECT_EQ(i.obs_dim, world.layout().size);
  EXPECT_EQ(i.graph_nodes, N);
  EXPECT_EQ(i.graph_uavs, 3);
  EXPECT_EQ(i.graph_features, F);
  EXPECT_EQ(i.graph_window, T);
  EXPECT_EQ(i.state_size, 16 + T * (N * F + N * N + N));
  EXPECT_DOUBLE_EQ(i.graph_position_m, m.predictor->scale.position_m);
  std::vector<float> obs(static_cast<size_t>(i.obs_dim), 0.5f),
      state(static_cast<size_t>(i.state_size)), action(4);
  EXPECT_EQ(coadm_onboard_decide(mod.get(), 0, obs.data(), obs.size(), state.data(), state.size(),
                                 action.data(), action.size()),
            COADM_ONBOARD_E_GRAPH);
  EXPECT_NE(std::string(coadm_onboard_last_error(mod.get())).find("coadm_onboard_decide_graph"),
            std::string::npos);
  // A frame of the wrong size.
  const std::vector<float> x(static_cast<size_t>(N * F - 1)), adj(static_cast<size_t>(N * N)),
      mask(static_cast<size_t>(N));
  const coadm_onboard_graph_frame bad{x.data(),   x.size(),    adj.data(),
                                      adj.size(), mask.data(), mask.size()};
  EXPECT_EQ(coadm_onboard_decide_graph(mod.get(), 0, obs.data(), obs.size(), &bad, state.data(),
                                       state.size(), action.data(), action.size()),
            COADM_ONBOARD_E_ARGUMENT);
  EXPECT_NE(std::string(coadm_onboard_last_error(mod.get())).find("frame x"), std::string::npos);
  EXPECT_EQ(coadm_onboard_decide_graph(mod.get(), 0, obs.data(), obs.size(), nullptr, state.data(),
                                       state.size(), action.data(), action.size()),
            COADM_ONBOARD_E_ARGUMENT);

  // The graph entry point on a plain actor.
  random_model(rl::ActorShape{world.layout().size, 3, 16, 4}, 5).save(tmp("plain.pt"));
  const Module plain = open_module(tmp("plain.pt"));
  std::vector<float> h(16);
  EXPECT_EQ(coadm_onboard_decide_graph(plain.get(), 0, obs.data(), obs.size(), &bad, h.data(),
                                       h.size(), action.data(), action.size()),
            COADM_ONBOARD_E_GRAPH);
}

TEST(Onboard, ResetZeroesTheStateAndRestartsTheSequence) {
  const rl::ActorModel m = random_model(rl::ActorShape{12, 2, 16, 4}, 7);
  m.save(tmp("reset.pt"));
  const Module mod = open_module(tmp("reset.pt"));
  Rng rng(8);
  std::vector<std::vector<float>> obs(5, std::vector<float>(12));
  for (auto& o : obs) {
    for (float& x : o) x = static_cast<float>(rng.normal(1.0, 3.0));
  }
  std::vector<float> state(16, 0.0f);
  auto run = [&] {
    std::vector<float> out;
    for (const auto& o : obs) {
      std::array<float, 4> a{};
      EXPECT_EQ(coadm_onboard_decide(mod.get(), 1, o.data(), o.size(), state.data(), state.size(),
                                     a.data(), a.size()),
                COADM_ONBOARD_OK);
      out.insert(out.end(), a.begin(), a.end());
    }
    return out;
  };
  ASSERT_EQ(coadm_onboard_reset(mod.get(), state.data(), state.size()), COADM_ONBOARD_OK);
  const std::vector<float> once = run();
  int nonzero = 0;
  for (float x : state) nonzero += x != 0.0f;
  EXPECT_GT(nonzero, 0);
  // Carried on without a reset, the state makes other decisions ...
  EXPECT_FALSE(same_bits(run(), once));
  // ... after one, the same sequence again.
  ASSERT_EQ(coadm_onboard_reset(mod.get(), state.data(), state.size()), COADM_ONBOARD_OK);
  for (float x : state) EXPECT_EQ(x, 0.0f);
  EXPECT_TRUE(same_bits(run(), once));
}

TEST(Onboard, BadInputIsACodeAndAMessageAndChangesNothing) {
  const rl::ActorModel m = random_model(rl::ActorShape{6, 2, 4, 4}, 3);
  m.save(tmp("good.pt"));
  const std::string bytes = read_file(tmp("good.pt"));
  char err[512];
  coadm_onboard* out = reinterpret_cast<coadm_onboard*>(&err);  // must come back NULL
  auto expect_file_error = [&](const fs::path& path, const std::string& what) {
    out = reinterpret_cast<coadm_onboard*>(&err);
    EXPECT_EQ(coadm_onboard_open(path.c_str(), &out, err, sizeof err), COADM_ONBOARD_E_FILE)
        << path;
    EXPECT_EQ(out, nullptr);
    EXPECT_NE(std::string(err).find(path.string()), std::string::npos) << err;
    EXPECT_NE(std::string(err).find(what), std::string::npos) << err;
  };
  expect_file_error(tmp("missing.pt"), "missing.pt");
  write_text_atomic(tmp("truncated.pt"), bytes.substr(0, bytes.size() - 10));
  expect_file_error(tmp("truncated.pt"), "truncated");
  write_text_atomic(tmp("foreign.pt"), "PK\x03\x04 a zip file");
  expect_file_error(tmp("foreign.pt"), "not a COADM file");
  write_text_atomic(tmp("empty.pt"), "");
  expect_file_error(tmp("empty.pt"), "empty.pt");

  // NULL arguments to open; a short error buffer is cut and terminated.
  EXPECT_EQ(coadm_onboard_open(nullptr, &out, err, sizeof err), COADM_ONBOARD_E_ARGUMENT);
  EXPECT_NE(std::string(err).find("path is NULL"), std::string::npos) << err;
  EXPECT_EQ(coadm_onboard_open(tmp("good.pt").c_str(), nullptr, err, sizeof err),
            COADM_ONBOARD_E_ARGUMENT);
  EXPECT_EQ(coadm_onboard_open(tmp("missing.pt").c_str(), &out, nullptr, 0), COADM_ONBOARD_E_FILE);
  char small[8];
  std::memset(small, 'x', sizeof small);
  EXPECT_EQ(coadm_onboard_open(tmp("missing.pt").c_str(), &out, small, sizeof small),
            COADM_ONBOARD_E_FILE);
  EXPECT_EQ(std::strlen(small), sizeof small - 1);

  // NULL handle.
  std::vector<float> obs(6, 0.5f), state(4, 7.0f), action(4, 7.0f);
  coadm_onboard_info info{};
  EXPECT_EQ(coadm_onboard_get_info(nullptr, &info), COADM_ONBOARD_E_ARGUMENT);
  EXPECT_EQ(coadm_onboard_reset(nullptr, state.data(), state.size()), COADM_ONBOARD_E_ARGUMENT);
  EXPECT_EQ(coadm_onboard_decide(nullptr, 0, obs.data(), 6, state.data(), 4, action.data(), 4),
            COADM_ONBOARD_E_ARGUMENT);
  EXPECT_EQ(coadm_onboard_decide_graph(nullptr, 0, obs.data(), 6, nullptr, state.data(), 4,
                                       action.data(), 4),
            COADM_ONBOARD_E_ARGUMENT);
  EXPECT_STREQ(coadm_onboard_last_error(nullptr), "no module");
  coadm_onboard_close(nullptr);

  // Bad decisions: a code, a message naming the problem, state and action untouched.
  const Module mod = open_module(tmp("good.pt"));
  EXPECT_STREQ(coadm_onboard_last_error(mod.get()), "");
  auto expect_refused = [&](int rc, int want, const std::string& what) {
    EXPECT_EQ(rc, want) << what;
    const std::string msg = coadm_onboard_last_error(mod.get());
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
    for (float x : state) EXPECT_EQ(x, 7.0f) << what;
    for (float x : action) EXPECT_EQ(x, 7.0f) << what;
  };
  const int A = COADM_ONBOARD_E_ARGUMENT;
  expect_refused(coadm_onboard_get_info(mod.get(), nullptr), A, "info is NULL");
  expect_refused(coadm_onboard_reset(mod.get(), nullptr, 4), A, "state is NULL");
  expect_refused(coadm_onboard_reset(mod.get(), state.data(), 5), A,
                 "state has 5 floats, this actor needs 4");
  expect_refused(coadm_onboard_decide(mod.get(), 0, nullptr, 6, state.data(), 4, action.data(), 4),
                 A, "obs is NULL");
  expect_refused(coadm_onboard_decide(mod.get(), 0, obs.data(), 6, nullptr, 4, action.data(), 4), A,
                 "state is NULL");
  expect_refused(coadm_onboard_decide(mod.get(), 0, obs.data(), 6, state.data(), 4, nullptr, 4), A,
                 "action is NULL");
  expect_refused(
      coadm_onboard_decide(mod.get(), 0, obs.data(), 5, state.data(), 4, action.data(), 4), A,
      "obs has 5 floats, this actor needs 6");
  expect_refused(
      coadm_onboard_decide(mod.get(), 0, obs.data(), 6, state.data(), 3, action.data(), 4), A,
      "state has 3 floats");
  expect_refused(
      coadm_onboard_decide(mod.get(), 0, obs.data(), 6, state.data(), 4, action.data(), 2), A,
      "action has 2 floats");
  expect_refused(
      coadm_onboard_decide(mod.get(), 2, obs.data(), 6, state.data(), 4, action.data(), 4), A,
      "agent id 2 is outside 0..1");
  expect_refused(
      coadm_onboard_decide(mod.get(), -1, obs.data(), 6, state.data(), 4, action.data(), 4), A,
      "agent id -1");
  obs[3] = std::nanf("");
  expect_refused(
      coadm_onboard_decide(mod.get(), 0, obs.data(), 6, state.data(), 4, action.data(), 4), A,
      "obs[3] is not finite");
  obs[3] = INFINITY;
  expect_refused(
      coadm_onboard_decide(mod.get(), 0, obs.data(), 6, state.data(), 4, action.data(), 4), A,
      "obs[3] is not finite");
  obs[3] = 0.5f;
  // And the handle still works.
  EXPECT_EQ(coadm_onboard_decide(mod.get(), 0, obs.data(), 6, state.data(), 4, action.data(), 4),
            COADM_ONBOARD_OK);
  for (float x : action) EXPECT_LE(std::abs(x), 1.0f);

  EXPECT_STREQ(coadm_onboard_status_name(COADM_ONBOARD_OK), "ok");
  EXPECT_STREQ(coadm_onboard_status_name(COADM_ONBOARD_E_FILE), "file");
  EXPECT_STREQ(coadm_onboard_status_name(99), "unknown");
  EXPECT_EQ(coadm_onboard_abi_version(), COADM_ONBOARD_ABI_VERSION);
}

// One handle per UAV, each on its own thread: the same decisions as one
// thread flying them in turn.
TEST(Onboard, DistinctHandlesOnDistinctThreadsDecideIndependently) {
  const rl::ActorModel m = random_model(rl::ActorShape{20, 4, 32, 4}, 9);
  m.save(tmp("threads.pt"));
  constexpr int kUavs = 4, kSteps = 300;
  auto fly = [&](coadm_onboard* mod, int uav) {
    Rng rng(100 + static_cast<uint64_t>(uav));
    std::vector<float> obs(20), state(32, 0.0f), out;
    std::array<float, 4> a{};
    for (int k = 0; k < kSteps; ++k) {
      for (float& x : obs) x = static_cast<float>(rng.normal(1.0, 3.0));
      if (coadm_onboard_decide(mod, uav, obs.data(), obs.size(), state.data(), state.size(),
                               a.data(), a.size()) != COADM_ONBOARD_OK) {
        return std::vector<float>();
      }
      out.insert(out.end(), a.begin(), a.end());
    }
    return out;
  };
  std::vector<Module> mods;
  for (int i = 0; i < kUavs; ++i) mods.push_back(open_module(tmp("threads.pt")));
  std::vector<std::vector<float>> alone(kUavs), together(kUavs);
  for (int i = 0; i < kUavs; ++i)
    alone[static_cast<size_t>(i)] = fly(mods[static_cast<size_t>(i)].get(), i);
  std::vector<std::thread> threads;
  for (int i = 0; i < kUavs; ++i) {
    threads.emplace_back(
        [&, i] { together[static_cast<size_t>(i)] = fly(mods[static_cast<size_t>(i)].get(), i); });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < kUavs; ++i) {
    ASSERT_EQ(alone[static_cast<size_t>(i)].size(), static_cast<size_t>(kSteps * 4));
    EXPECT_TRUE(same_bits(together[static_cast<size_t>(i)], alone[static_cast<size_t>(i)]))
        << "UAV " << i;
  }
  EXPECT_FALSE(same_bits(alone[0], alone[1]));
}

TEST(Onboard, DecisionsAllocateNothing) {
#ifndef COADM_COUNT_MALLOCS
  GTEST_SKIP() << "counts allocations through glibc's malloc";
#else
  const sim::WorldConfig w = tiny_world();
  sim::World world(w, 3);
  // The deployed size, and an embedding actor.
  const rl::ActorModel plain = random_model(rl::ActorShape{world.layout().size, 7, 128, 4}, 41);
  plain.save(tmp("alloc.pt"));
  const Module mod = open_module(tmp("alloc.pt"));
  const coadm_onboard_info i = info_of(mod);
  std::vector<float> obs(static_cast<size_t>(i.obs_dim), 0.5f),
      state(static_cast<size_t>(i.state_size), 0.0f), action(4);
  g_mallocs = 0;
  g_count_mallocs = true;
  for (int k = 0; k < 5; ++k) {
    coadm_onboard_decide(mod.get(), k % 7, obs.data(), obs.size(), state.data(), state.size(),
                         action.data(), 4);
  }
  g_count_mallocs = false;
  EXPECT_EQ(g_mallocs.load(), 0) << "plain actor";

  rl::predict::PredictorShape ps = rl::predict::predictor_shape(w, 4);
  rl::ActorModel emb =
      random_model(rl::ActorShape{world.layout().size + ps.lstm_hidden, 3, 16, 4}, 42);
  emb.predictor =
      rl::ActorPredictor{rl::predict::PredictorModel(ps), rl::predict::graph_scale(w), true};
  emb.save(tmp("alloc_emb.pt"));
  const Module gm = open_module(tmp("alloc_emb.pt"));
  const coadm_onboard_info gi = info_of(gm);
  std::vector<float> gstate(static_cast<size_t>(gi.state_size), 0.0f);
  const std::vector<float> x(static_cast<size_t>(gi.graph_nodes * gi.graph_features), 0.1f),
      adj(static_cast<size_t>(gi.graph_nodes * gi.graph_nodes), 0.0f),
      mask(static_cast<size_t>(gi.graph_nodes), 1.0f);
  const coadm_onboard_graph_frame f{x.data(),   x.size(),    adj.data(),
                                    adj.size(), mask.data(), mask.size()};
  g_mallocs = 0;
  g_count_mallocs = true;
  int failed = 0;
  for (int k = 0; k < 5; ++k) {
    failed += coadm_onboard_decide_graph(gm.get(), k % 3, obs.data(), obs.size(), &f, gstate.data(),
                                         gstate.size(), action.data(), 4) != COADM_ONBOARD_OK;
  }
  g_count_mallocs = false;
  EXPECT_EQ(failed, 0) << coadm_onboard_last_error(gm.get());
  EXPECT_EQ(g_mallocs.load(), 0) << "embedding actor";
  // The counter counts allocations in the library too: opening one allocates.
  g_mallocs = 0;
  g_count_mallocs = true;
  const Module another = open_module(tmp("alloc.pt"));
  g_count_mallocs = false;
  EXPECT_GT(g_mallocs.load(), 0);
#endif
}

// onboard_c_api.c includes the header as C99 (pedantic, warnings as errors)
// and flies a few decisions through it; its actions are the C++ caller's.
TEST(Onboard, HeaderCompilesAsCAndWorksFromC) {
  const rl::ActorModel m = random_model(rl::ActorShape{10, 3, 8, 4}, 11);
  m.save(tmp("c.pt"));
  std::array<float, 4> from_c{};
  ASSERT_EQ(coadm_onboard_c_fly(tmp("c.pt").c_str(), 2, 6, 0.25f, from_c.data()), COADM_ONBOARD_OK);
  const Module mod = open_module(tmp("c.pt"));
  std::vector<float> obs(10, 0.25f), state(8, 0.0f);
  std::array<float, 4> a{};
  for (int k = 0; k < 6; ++k) {
    ASSERT_EQ(coadm_onboard_decide(mod.get(), 2, obs.data(), 10, state.data(), 8, a.data(), 4),
              COADM_ONBOARD_OK);
  }
  EXPECT_TRUE(same_bits(from_c, a));
  EXPECT_EQ(coadm_onboard_c_fly(tmp("missing.pt").c_str(), 0, 1, 0.0f, from_c.data()),
            COADM_ONBOARD_E_FILE);
}

namespace {

std::string command_output(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return {};
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  pclose(p);
  return out;
}

}  // namespace

// The shared library needs no libtorch (nor anything that pulls it in) and
// exports the C functions only (no C++ symbol, not even libstdc++'s).
TEST(Onboard, LibraryIsTorchFreeAndExportsOnlyTheCInterface) {
  const std::string lib = COADM_ONBOARD_LIB;
  const std::string ldd = command_output("ldd '" + lib + "'");
  // Only the libraries' names and paths: the load addresses ldd prints in
  // parentheses are random hex, and "0x...c10..." is not libc10.
  std::string deps;
  for (size_t pos = 0; pos < ldd.size();) {
    const size_t nl = std::min(ldd.find('\n', pos), ldd.size());
    const std::string line = ldd.substr(pos, nl - pos);
    deps += line.substr(0, line.find(" (0x")) + '\n';
    pos = nl + 1;
  }
  ASSERT_NE(deps.find("libstdc++"), std::string::npos) << ldd;  // ldd did run
  for (const char* torch : {"torch", "c10", "libgomp", "openblas"}) {
    EXPECT_EQ(deps.find(torch), std::string::npos) << torch << " in\n" << ldd;
  }
  const std::string syms = command_output("nm -D --defined-only '" + lib + "'");
  int c_functions = 0;
  size_t pos = 0;
  while (pos < syms.size()) {
    const size_t nl = syms.find('\n', pos);
    const std::string line =
        syms.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos);
    pos = nl == std::string::npos ? syms.size() : nl + 1;
    // "ADDRESS TYPE NAME": every exported symbol is a function of the C interface.
    const size_t sp = line.find(' ');
    if (sp == std::string::npos || sp + 2 >= line.size()) continue;
    const std::string name = line.substr(sp + 3);
    EXPECT_EQ(name.rfind("coadm_onboard_", 0), 0u) << name;
    c_functions += line[sp + 1] == 'T';
  }
  EXPECT_EQ(c_functions, 9) << syms;
}

}  // namespace coadm
