// Writes the seed corpora of the fuzz targets (fuzz/corpus/<target>/) from
// what the project itself writes: experience, policy, spec and status
// messages, an actor file, a flown episode's trajectory, and the repository's
// configs, meshes and CSVs (with each target's selector byte in front).
//   fuzz_make_seeds SOURCE_DIR OUT_DIR      (scripts/fuzz.sh --seeds runs it)
// The seeds it writes are committed; inputs a fuzzer found faults with are
// added beside them by hand (crash-*), so that the test suite replays them.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/rng.hpp"
#include "edgecloud/wire.hpp"
#include "fuzz.hpp"
#include "rl/actor_model.hpp"
#include "sim/config.hpp"
#include "sim/scripted.hpp"
#include "sim/trajectory.hpp"
#include "sim/world.hpp"

namespace fs = std::filesystem;
using namespace coadm;

namespace {

void put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary | std::ios::trunc) << bytes;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Items of the experience target's layout (fuzz/targets/experience.cpp).
edgecloud::ExperienceChunk chunk(int items) {
  const rl::SequenceLayout L = fuzz::experience_layout();
  Rng rng(7);
  edgecloud::ExperienceChunk c;
  c.edge = "edge-1";
  c.env_steps = 48;
  c.uav_decisions = 3 * items * L.length;
  c.items.count = static_cast<size_t>(items);
  c.items.payload.assign(static_cast<size_t>(items) * L.size(), 0.0f);
  for (int s = 0; s < items; ++s) {
    float* it = c.items.payload.data() + static_cast<size_t>(s) * L.size();
    for (size_t k = 0; k < L.h0_size(); ++k) it[k] = static_cast<float>(rng.uniform(-1.0, 1.0));
    for (int f = 0; f < L.frames(); ++f) {
      float* fr = it + L.frame_begin(f);
      for (size_t k = 0; k < static_cast<size_t>(L.n * L.obs_dim + L.state_dim); ++k) {
        fr[k] = static_cast<float>(rng.normal());
      }
      for (int k = 0; k < L.n * L.action_dim; ++k) fr[L.action_off() + k] = static_cast<float>(rng.uniform(-1.0, 1.0));
      for (int i = 0; i < L.n; ++i) {
        fr[L.reward_off() + i] = static_cast<float>(rng.normal());
        fr[L.alive_off() + i] = 1.0f;
      }
      fr[L.frame_ok_off()] = 1.0f;
      fr[L.step_ok_off()] = f + 1 < L.frames() ? 1.0f : 0.0f;
    }
  }
  c.items.keys.assign(static_cast<size_t>(items) * L.key_dim(), 0.5f);
  c.items.danger.assign(static_cast<size_t>(items), 0);
  c.items.loss_frames = items * L.length;
  sim::EpisodeSummary e;
  e.env = 0;
  e.time_s = 12.5;
  e.return_mean = 3.0;
  e.uavs_done = 3;
  c.episodes.push_back(e);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: fuzz_make_seeds SOURCE_DIR OUT_DIR\n";
    return 2;
  }
  const fs::path src = argv[1], out = argv[2];
  try {
    // Experience: a message with items, one without, one from another edge.
    put(out / "experience", "items-2", edgecloud::encode_experience(chunk(2), "fuzz", 1, 1));
    put(out / "experience", "items-0", edgecloud::encode_experience(chunk(0), "fuzz", 3, 9));
    edgecloud::ExperienceChunk other = chunk(1);
    other.edge = "edge-2";
    put(out / "experience", "unregistered-edge", edgecloud::encode_experience(other, "fuzz", 1, 1));

    // Control messages, behind their selector byte (fuzz/targets/control.cpp).
    rl::ActorShape shape;
    shape.obs_dim = 6;
    shape.n_agents = 2;
    shape.hidden = 4;
    rl::ActorModel actor(shape);
    actor.airframe = "multirotor";
    edgecloud::PolicySnapshot snap;
    snap.version = 12;
    snap.env_steps = 4096;
    snap.actor_bytes = actor.to_bundle().serialize();
    put(out / "control", "policy", std::string(1, '\0') + edgecloud::encode_policy(snap, "fuzz"));
    edgecloud::RunSpec spec;
    spec.run = "fuzz";
    spec.item_size = 100;
    spec.key_dim = 6;
    put(out / "control", "spec", std::string(1, '\1') + edgecloud::encode_spec(spec));
    edgecloud::EdgeStatus st;
    st.edge = "edge-1";
    st.worlds = 8;
    st.env_steps = 1000;
    st.steps_per_s = 250;
    put(out / "control", "status", std::string(1, '\2') + edgecloud::encode_status(st));

    // An actor file of each head.
    put(out / "actor", "gaussian.pt", actor.to_bundle().serialize());
    shape.q_actions = 45;
    rl::ActorModel q(shape);
    q.airframe = "fixedwing";
    q.algo = "qmix";
    put(out / "actor", "q-head.pt", q.to_bundle().serialize());

    // A trajectory: the tiny scenario flown by the potential-field controller.
    sim::WorldConfig wc = sim::resolve_world_config("multirotor", (src / "configs/scenarios/tiny.yaml").string());
    sim::World w(wc, 1);
    sim::TrajectoryRecorder rec;
    w.set_observer(&rec);
    w.reset(5);
    sim::PotentialFieldPolicy pf;
    const int n = wc.episode.n_uav;
    std::vector<float> act(static_cast<size_t>(n) * sim::kActionDim), rnn;
    for (int k = 0; k < 40 && !w.episode_over(); ++k) {
      for (int i = 0; i < n; ++i) {
        pf.act(w.observation(i), rnn, std::span<float>(act.data() + i * sim::kActionDim, sim::kActionDim));
      }
      w.step(act);
    }
    const fs::path traj = out / "trajectory" / "tiny-40-decisions.traj";
    fs::create_directories(traj.parent_path());
    sim::write_trajectory(traj.string(), rec.trajectory(w));

    // The repository's own text files, behind their selector bytes.
    for (const char* a : {"multirotor.yaml", "fixedwing.yaml"}) {
      put(out / "config", std::string("airframe-") + a, '\0' + slurp(src / "configs/airframes" / a));
    }
    for (const auto& e : fs::directory_iterator(src / "configs/scenarios")) {
      if (e.path().extension() == ".yaml") {
        put(out / "config", "world-" + e.path().filename().string(), '\1' + slurp(e.path()));
      }
    }
    for (const char* t : {"tests/data/learn/tiny_qmix.yaml", "configs/train/coadm.yaml"}) {
      put(out / "config", "train-" + fs::path(t).filename().string(), '\2' + slurp(src / t));
    }
    const char* planners[] = {"apfcp", "appatt", "orca", "pico"};
    for (int k = 0; k < 4; ++k) {
      put(out / "config", std::string("planner-") + planners[k] + ".yaml",
          static_cast<char>(3 + k) + slurp(src / "configs/planners" / (std::string(planners[k]) + ".yaml")));
    }
    // CSVs the evaluation reads back (first 40 rows).
    auto head = [](const std::string& text, int lines) {
      size_t at = 0;
      for (int k = 0; k < lines && at != std::string::npos; ++k) at = text.find('\n', at + 1);
      return at == std::string::npos ? text : text.substr(0, at + 1);
    };
    put(out / "episodes_csv", "episodes.csv",
        '\0' + head(slurp(src / "docs/results/main-job-planner-free/episodes.csv"), 40));
    put(out / "episodes_csv", "eval.csv",
        '\1' + head(slurp(src / "docs/results/baselines-shared-levers/qmix/eval.csv"), 40));
    put(out / "obj", "cube.obj",
        "# a unit cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
        "f 1 2 3 4\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
    put(out / "obj", "normals-and-textures.obj",
        "o tri\nv 0 0 0\nv 2 0 0\nv 0 2 1.5\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf -3 -2 -1\n");
  } catch (const std::exception& e) {
    std::cerr << "fuzz_make_seeds: " << e.what() << "\n";
    return 1;
  }
  std::cout << "seeds written under " << out << "\n";
  return 0;
}
