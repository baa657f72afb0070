// An edge's experience message through the cloud's validation
// (edgecloud::decode_experience), with the sizes of a real run's items (a
// layout of 3 UAVs, so every field's range check runs) and without one.
#include "edgecloud/wire.hpp"
#include "fuzz.hpp"

namespace {

coadm::edgecloud::ExperienceShape shape(bool with_layout) {
  const coadm::rl::SequenceLayout L = coadm::fuzz::experience_layout();
  coadm::edgecloud::ExperienceShape s;
  s.run = "fuzz";
  s.item_size = L.size();
  s.key_dim = L.key_dim();
  s.graph_nodes = 3;
  s.n_uav = L.n;
  s.length = L.length;
  s.max_env_steps = 4096;
  if (with_layout) s.layout = L;
  s.reward_bound = 50;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const coadm::edgecloud::ExperienceShape with = shape(true), without = shape(false);
  const auto edge = [](const std::string& id) { return id == "edge-1"; };
  coadm::fuzz::refused_or_valid([&] {
    coadm::edgecloud::decode_experience(coadm::fuzz::bytes(data, size), with, edge);
    coadm::edgecloud::decode_experience(coadm::fuzz::bytes(data, size), without, edge);
  });
  return 0;
}
