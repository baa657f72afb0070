// The deployed actor: file round trip (identical actions), errors on bad
// files, the sim::Policy wrapper's checks, the GRU against a scalar reference.
#include "rl/actor_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "core/files.hpp"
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

}  // namespace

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

}  // namespace coadm::rl
