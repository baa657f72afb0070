// A trajectory file (coadm sim --save / coadm metrics' input).
#include "fuzz.hpp"
#include "sim/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& file = coadm::fuzz::scratch_file(coadm::fuzz::bytes(data, size), ".traj");
  coadm::fuzz::refused_or_valid([&] { coadm::sim::read_trajectory(file); });
  return 0;
}
