// The one registry of methods the evaluation harness can run, looked up by
// name: classical planners now, learned policies (`coadm --policy FILE`)
// when the learner registers itself. The harness never names a method.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sim/policy.hpp"

namespace coadm::eval {

struct MethodArgs {
  std::string params_file;  // planner parameters (YAML); empty: built-in defaults
  std::string policy_file;  // learned policy weights; required by learned methods
  sim::AirframeType airframe = sim::AirframeType::kMultirotor;
};

struct MethodSpec {
  std::string name;
  std::string description;
  bool needs_policy_file = false;
  std::function<std::unique_ptr<sim::Policy>(const MethodArgs&)> make;
};

class MethodRegistry {
 public:
  void add(MethodSpec spec);
  // Throws UserError naming the method and listing the known ones.
  const MethodSpec& find(const std::string& name) const;
  bool contains(const std::string& name) const;
  std::vector<std::string> names() const;
  // Builds a policy; checks the policy file of learned methods is readable.
  std::unique_ptr<sim::Policy> make(const std::string& name, const MethodArgs& args) const;

 private:
  std::vector<MethodSpec> specs_;
};

// The registry with every built-in method (apfcp, appatt, pico, orca and the
// scripted `reference` controller of coadm sim).
MethodRegistry& methods();

}  // namespace coadm::eval
