#include "eval/registry.hpp"

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "planners/apfcp.hpp"
#include "planners/appatt.hpp"
#include "planners/orca.hpp"
#include "planners/pico.hpp"
#include "rl/actor_model.hpp"
#include "sim/scripted.hpp"

namespace coadm::eval {

void MethodRegistry::add(MethodSpec spec) {
  if (contains(spec.name)) throw InternalError("method registered twice: " + spec.name);
  specs_.push_back(std::move(spec));
}

bool MethodRegistry::contains(const std::string& name) const {
  for (const auto& s : specs_) {
    if (s.name == name) return true;
  }
  return false;
}

std::vector<std::string> MethodRegistry::names() const {
  std::vector<std::string> n;
  for (const auto& s : specs_) n.push_back(s.name);
  return n;
}

const MethodSpec& MethodRegistry::find(const std::string& name) const {
  for (const auto& s : specs_) {
    if (s.name == name) return s;
  }
  std::string known;
  for (const auto& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
  throw UserError("unknown method '" + name + "' (available: " + known + ")");
}

std::unique_ptr<sim::Policy> MethodRegistry::make(const std::string& name,
                                                  const MethodArgs& args) const {
  const MethodSpec& s = find(name);
  if (s.needs_policy_file) {
    if (args.policy_file.empty()) throw UserError("method '" + name + "' needs --policy FILE");
    if (!std::ifstream(args.policy_file).good()) {
      throw UserError("cannot read policy file '" + args.policy_file + "' for method '" + name + "'");
    }
  }
  if (!args.params_file.empty() && !std::filesystem::is_regular_file(args.params_file)) {
    throw UserError("parameter file of method '" + name + "' not found: " + args.params_file);
  }
  return s.make(args);
}

MethodRegistry& methods() {
  static MethodRegistry r = [] {
    MethodRegistry m;
    m.add({"apfcp", "improved artificial potential field + consensus formation control", false,
           [](const MethodArgs& a) { return planners::make_apfcp(a.params_file); }});
    m.add({"appatt", "elliptical tangent-graph planner with B-spline smoothing", false,
           [](const MethodArgs& a) { return planners::make_appatt(a.params_file); }});
    m.add({"pico", "receding-horizon optimization with a graph formation-similarity cost (NLopt)",
           false, [](const MethodArgs& a) { return planners::make_pico(a.params_file); }});
    m.add({"orca", "ORCA-3D reciprocal velocity obstacles, one LP per UAV", false,
           [](const MethodArgs& a) { return planners::make_orca(a.params_file); }});
    m.add({"coadm", "COADM trained with no planner: --policy runs/NAME/actor.pt from coadm train", true,
           [](const MethodArgs& a) { return rl::load_actor_policy(a.policy_file, a.airframe, "coadm"); }});
    m.add({"coadm-bc",
           "COADM distilled from a planner (its demonstrations, labels and behaviour cloning, e.g. "
           "PICO): --policy an actor of coadm train --config configs/train/coadm-bc-*.yaml",
           true,
           [](const MethodArgs& a) { return rl::load_actor_policy(a.policy_file, a.airframe, "coadm-bc"); }});
    // The learned baselines (rl/learn/baselines.hpp): actor files of coadm train --algo NAME.
    const std::pair<const char*, const char*> learned[] = {
        {"qmix", "QMIX: recurrent per-agent Q over the discrete actions, monotonic mixer"},
        {"ma2d3qn", "MA2D3QN: multi-agent dueling double DQN over the discrete actions"},
        {"matd3", "MATD3: deterministic actors, twin centralized critics per agent"},
        {"maddpg", "MADDPG: deterministic actors, one centralized critic per agent"}};
    for (const auto& [name, what] : learned) {
      m.add({name, std::string(what) + ": --policy runs/NAME/actor.pt from coadm train --algo " + name, true,
             [algo = std::string(name)](const MethodArgs& a) {
               return rl::load_actor_policy(a.policy_file, a.airframe, algo);
             }});
    }
    m.add({"reference", "the scripted potential-field controller of coadm sim", false,
           [](const MethodArgs&) { return std::make_unique<sim::PotentialFieldPolicy>(); }});
    return m;
  }();
  return r;
}

}  // namespace coadm::eval
