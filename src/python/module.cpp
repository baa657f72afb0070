// coadm._coadm: the C++ world, the vectorized worlds, the methods (planners
// and actor files) and the metrics for Python (pybind11). The Python side
// (python/coadm/__init__.py) builds the PettingZoo-style environment on it.
//
// Arrays: observations and states are float32, actions float32 (n x 4) in
// [-1, 1]; statuses int8 (0 flying, 1 done, 2 crashed). World's getters copy
// (a small array per decision); VecEnv's buffers are zero-copy views of the
// C++ batch buffers, valid until the next step() or reset() overwrites them.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "eval/registry.hpp"
#include "metrics/metrics.hpp"
#include "sim/config.hpp"
#include "sim/reward.hpp"
#include "sim/rollout.hpp"
#include "sim/trajectory.hpp"
#include "sim/vec_env.hpp"
#include "sim/world.hpp"

namespace py = pybind11;

namespace coadm::python {

namespace {

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

sim::WorldConfig world_config(const std::string& uav, const std::string& scenario, int obstacles) {
  if (obstacles < -1 || obstacles > 100000) {
    throw py::value_error(fmt::format("obstacles={}: 0 to 100000, or -1 for the scenario's count", obstacles));
  }
  try {
    return sim::resolve_world_config(uav, scenario, obstacles);
  } catch (const UserError& e) {
    throw py::value_error(e.what());
  }
}

// Checks an action array's shape; returns its data (float32, C order).
FloatArray actions_of(const py::handle& a, std::vector<py::ssize_t> shape, const char* what) {
  FloatArray arr = FloatArray::ensure(a);
  if (!arr) throw py::value_error(fmt::format("{}: not convertible to a float32 array", what));
  bool ok = arr.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t d = 0; ok && d < shape.size(); ++d) ok = arr.shape(static_cast<py::ssize_t>(d)) == shape[d];
  if (!ok) {
    std::vector<py::ssize_t> got(arr.shape(), arr.shape() + arr.ndim());
    throw py::value_error(
        fmt::format("{}: shape ({}) expected, got ({})", what, fmt::join(shape, ", "), fmt::join(got, ", ")));
  }
  return arr;
}

template <typename T>
py::array_t<T> copy_of(std::span<const T> s, std::vector<py::ssize_t> shape) {
  py::array_t<T> a(shape);
  std::copy(s.begin(), s.end(), a.mutable_data());
  return a;
}

// A read-only NumPy view of a C++ buffer owned by `owner` (kept alive by it).
template <typename T>
py::array view_of(std::span<const T> s, std::vector<py::ssize_t> shape, py::handle owner) {
  py::array a(py::dtype::of<T>(), shape, s.data(), owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::object json_to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// One swarm in one world, recording its trajectory.
class PyWorld {
 public:
  PyWorld(const std::string& uav, const std::string& scenario, int obstacles, uint64_t seed)
      : world_(world_config(uav, scenario, obstacles), seed) {
    world_.set_observer(&recorder_);
    world_.reset(seed);
  }
  void reset(uint64_t seed) { world_.reset(seed); }
  void step(const py::handle& actions) {
    if (world_.episode_over()) throw py::value_error("step(): the episode is over; reset() first");
    const FloatArray a = actions_of(actions, {world_.n_uav(), sim::kActionDim}, "actions");
    world_.step(std::span<const float>(a.data(), static_cast<size_t>(a.size())));
  }
  py::array_t<float> observations() const {
    return copy_of(world_.features(), {world_.n_uav(), world_.layout().size});
  }
  py::array_t<float> global_state() const { return copy_of(world_.global_state(), {world_.layout().global_size}); }
  py::array_t<float> rewards() const {
    return copy_of(std::span<const float>(world_.state().reward), {world_.n_uav()});
  }
  py::array_t<float> reward_terms() const {
    return copy_of(std::span<const float>(world_.state().reward_terms), {world_.n_uav(), sim::kNumRewardTerms});
  }
  py::array_t<int8_t> status() const {
    py::array_t<int8_t> a(world_.n_uav());
    for (int i = 0; i < world_.n_uav(); ++i) a.mutable_at(i) = static_cast<int8_t>(world_.state().status[static_cast<size_t>(i)]);
    return a;
  }
  std::vector<std::string> causes() const {
    std::vector<std::string> c;
    for (auto x : world_.state().cause) c.emplace_back(sim::to_string(x));
    return c;
  }
  py::array_t<double> positions() const {
    py::array_t<double> a({world_.n_uav(), 3});
    for (int i = 0; i < world_.n_uav(); ++i) {
      for (int k = 0; k < 3; ++k) a.mutable_at(i, k) = world_.state().pos[static_cast<size_t>(i)][k];
    }
    return a;
  }
  py::object result() const { return json_to_python(sim::episode_result(world_)); }
  void write_trajectory(const std::string& path) const {
    try {
      sim::write_trajectory(path, recorder_.trajectory(world_));
    } catch (const UserError& e) {
      throw py::value_error(e.what());
    }
  }
  sim::World& world() { return world_; }
  const sim::World& world() const { return world_; }

 private:
  sim::TrajectoryRecorder recorder_;
  sim::World world_;
};

// A method of the registry (planner or actor file) flying every UAV of a world.
class PyPolicy {
 public:
  PyPolicy(const std::string& method, const std::string& policy_file, const std::string& params_file,
           const std::string& airframe) {
    eval::MethodArgs a;
    a.policy_file = policy_file;
    a.params_file = params_file;
    try {
      a.airframe = sim::airframe_type_from_string(airframe);
      policy_ = eval::methods().make(method, a);
    } catch (const UserError& e) {
      throw py::value_error(e.what());
    }
    method_ = method;
  }
  std::string name() const { return method_; }
  // The start of an episode in `world`: configure and reset every UAV's memory.
  void reset(PyWorld& w) {
    policy_->configure(w.world().policy_spec());
    rs_ = policy_->recurrent_size();
    recurrent_.assign(static_cast<size_t>(w.world().n_uav() * rs_), 0.0f);
    for (int i = 0; i < w.world().n_uav(); ++i) {
      policy_->reset(i, std::span<float>(recurrent_.data() + i * rs_, static_cast<size_t>(rs_)));
    }
    configured_ = true;
  }
  // Actions (n x 4) for the world's current observations (0 for UAVs not flying).
  py::array_t<float> act(PyWorld& w) {
    if (!configured_) reset(w);
    const sim::World& world = w.world();
    const int n = world.n_uav();
    py::array_t<float> out({n, sim::kActionDim});
    float* a = out.mutable_data();
    std::fill(a, a + n * sim::kActionDim, 0.0f);
    for (int i = 0; i < n; ++i) {
      if (world.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      policy_->act(world.observation(i), std::span<float>(recurrent_.data() + i * rs_, static_cast<size_t>(rs_)),
                   std::span<float>(a + i * sim::kActionDim, sim::kActionDim));
    }
    return out;
  }
  // Flies the world's current episode to its end in C++ (the loop of coadm
  // eval, sim::rollout); the episode's result.
  py::object fly(PyWorld& w) {
    policy_->configure(w.world().policy_spec());
    sim::rollout(w.world(), *policy_);
    configured_ = false;
    return w.result();
  }

 private:
  std::string method_;
  std::unique_ptr<sim::Policy> policy_;
  std::vector<float> recurrent_;
  int rs_ = 0;
  bool configured_ = false;
};

class PyVecEnv {
 public:
  PyVecEnv(const std::string& uav, const std::string& scenario, int obstacles, int num_envs, uint64_t seed,
           int threads)
      : env_(checked(uav, scenario, obstacles, num_envs, threads), num_envs, seed, threads) {}
  static sim::WorldConfig checked(const std::string& uav, const std::string& scenario, int obstacles, int num_envs,
                                  int threads) {
    if (num_envs < 1 || num_envs > 4096) throw py::value_error(fmt::format("num_envs={}: 1 to 4096", num_envs));
    if (threads < 1 || threads > 256) throw py::value_error(fmt::format("threads={}: 1 to 256", threads));
    return world_config(uav, scenario, obstacles);
  }
  void reset() { env_.reset(); }
  void step(const py::handle& actions) { step_repeat(actions, 1); }
  // The same actions for `times` steps in one call (the C++ loop without
  // Python in between: the reference of the binding's overhead benchmark).
  void step_repeat(const py::handle& actions, int times) {
    if (times < 1) throw py::value_error(fmt::format("times={}: at least 1", times));
    const FloatArray a = actions_of(actions, {env_.num_envs(), env_.n_uav(), sim::kActionDim}, "actions");
    const std::span<const float> span(a.data(), static_cast<size_t>(a.size()));
    py::gil_scoped_release unlocked;
    for (int k = 0; k < times; ++k) env_.step(span);
  }
  sim::VecEnv& env() { return env_; }

 private:
  sim::VecEnv env_;
};

}  // namespace

PYBIND11_MODULE(_coadm, m) {
  m.doc() = "COADM's simulator, methods and metrics (C++); use the coadm package on top of it";
  m.attr("ACTION_DIM") = sim::kActionDim;
  std::vector<std::string> terms;
  for (int t = 0; t < sim::kNumRewardTerms; ++t) terms.emplace_back(sim::reward_term_name(t));
  m.attr("REWARD_TERMS") = terms;
  m.attr("CRASH_CAUSES") = sim::crash_cause_names();

  py::class_<PyWorld>(m, "World")
      .def(py::init<const std::string&, const std::string&, int, uint64_t>(), py::arg("uav") = "multirotor",
           py::arg("scenario") = "forest", py::arg("obstacles") = -1, py::arg("seed") = 1)
      .def("reset", &PyWorld::reset, py::arg("seed"))
      .def("step", &PyWorld::step, py::arg("actions"))
      .def("observations", &PyWorld::observations)
      .def("global_state", &PyWorld::global_state)
      .def("rewards", &PyWorld::rewards)
      .def("reward_terms", &PyWorld::reward_terms)
      .def("status", &PyWorld::status)
      .def("causes", &PyWorld::causes)
      .def("positions", &PyWorld::positions)
      .def("result", &PyWorld::result)
      .def("write_trajectory", &PyWorld::write_trajectory, py::arg("path"))
      .def_property_readonly("n_uav", [](const PyWorld& w) { return w.world().n_uav(); })
      .def_property_readonly("obs_dim", [](const PyWorld& w) { return w.world().layout().size; })
      .def_property_readonly("state_dim", [](const PyWorld& w) { return w.world().layout().global_size; })
      .def_property_readonly("episode_over", [](const PyWorld& w) { return w.world().episode_over(); })
      .def_property_readonly("episode_end", [](const PyWorld& w) { return std::string(sim::to_string(w.world().episode_end())); })
      .def_property_readonly("time_s", [](const PyWorld& w) { return w.world().state().time_s; })
      .def_property_readonly("decision", [](const PyWorld& w) { return w.world().state().decision; })
      .def_property_readonly("time_limit_s", [](const PyWorld& w) { return w.world().config().episode.time_limit_s; })
      .def_property_readonly("decision_dt_s", [](const PyWorld& w) { return w.world().config().episode.decision_dt_s; })
      .def_property_readonly("team_reward", [](const PyWorld& w) { return w.world().state().team_reward; })
      .def_property_readonly("scenario_seed", [](const PyWorld& w) { return w.world().scenario_seed(); })
      .def_property_readonly("airframe", [](const PyWorld& w) { return std::string(sim::to_string(w.world().config().airframe.type)); });

  py::class_<PyPolicy>(m, "Policy")
      .def(py::init<const std::string&, const std::string&, const std::string&, const std::string&>(),
           py::arg("method"), py::arg("policy_file") = "", py::arg("params_file") = "",
           py::arg("airframe") = "multirotor")
      .def_property_readonly("name", &PyPolicy::name)
      .def("reset", &PyPolicy::reset, py::arg("world"))
      .def("act", &PyPolicy::act, py::arg("world"))
      .def("fly", &PyPolicy::fly, py::arg("world"));
  m.def("methods", [] { return eval::methods().names(); });
  py::class_<PyVecEnv>(m, "VecEnv")
      .def(py::init<const std::string&, const std::string&, int, int, uint64_t, int>(), py::arg("uav") = "multirotor",
           py::arg("scenario") = "forest", py::arg("obstacles") = -1, py::arg("num_envs") = 8, py::arg("seed") = 1,
           py::arg("threads") = 1)
      .def("reset", &PyVecEnv::reset)
      .def("step", &PyVecEnv::step, py::arg("actions"))
      .def("step_repeat", &PyVecEnv::step_repeat, py::arg("actions"), py::arg("times"))
      .def_property_readonly("num_envs", [](PyVecEnv& v) { return v.env().num_envs(); })
      .def_property_readonly("n_uav", [](PyVecEnv& v) { return v.env().n_uav(); })
      .def_property_readonly("obs_dim", [](PyVecEnv& v) { return v.env().obs_dim(); })
      .def_property_readonly("state_dim", [](PyVecEnv& v) { return v.env().state_dim(); })
      .def_property_readonly("obs", [](py::object self) {
        auto& v = self.cast<PyVecEnv&>().env();
        return view_of(v.obs(), {v.num_envs(), v.n_uav(), v.obs_dim()}, self);
      })
      .def_property_readonly("state", [](py::object self) {
        auto& v = self.cast<PyVecEnv&>().env();
        return view_of(v.state(), {v.num_envs(), v.state_dim()}, self);
      })
      .def_property_readonly("reward", [](py::object self) {
        auto& v = self.cast<PyVecEnv&>().env();
        return view_of(v.reward(), {v.num_envs(), v.n_uav()}, self);
      })
      .def_property_readonly("done", [](py::object self) {
        auto& v = self.cast<PyVecEnv&>().env();
        return view_of(v.done(), {v.num_envs(), v.n_uav()}, self);
      })
      .def_property_readonly("ended", [](py::object self) {
        auto& v = self.cast<PyVecEnv&>().env();
        return view_of(v.ended(), {v.num_envs()}, self);
      })
      .def_property_readonly("total_steps", [](PyVecEnv& v) { return v.env().total_steps(); });

  m.def(
      "metrics",
      [](const std::string& path) {
        try {
          return json_to_python(metrics::to_json(metrics::compute_episode(sim::read_trajectory(path)), false));
        } catch (const UserError& e) {
          throw py::value_error(e.what());
        }
      },
      py::arg("path"), "the metrics of one trajectory file (CT, VSSIM, extra distance, ...), as coadm metrics");
}

}  // namespace coadm::python
