// The YAML files a user writes: an airframe, a world (scenario) on the
// multi-rotor, a training configuration and each planner's parameters. The
// first byte picks the loader; the rest is the file. Bases and scenario files
// a file names are looked up beside the scratch file (none there: a clear
// refusal).
#include "fuzz.hpp"
#include "planners/apfcp.hpp"
#include "planners/appatt.hpp"
#include "planners/orca.hpp"
#include "planners/pico.hpp"
#include "rl/train_config.hpp"
#include "sim/airframe.hpp"
#include "sim/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string& file = coadm::fuzz::scratch_file(coadm::fuzz::bytes(data + 1, size - 1), ".yaml");
  static const coadm::sim::AirframeParams multirotor = coadm::sim::multirotor_preset();
  coadm::fuzz::refused_or_valid([&] {
    switch (data[0] % 7) {
      case 0: coadm::sim::load_airframe(file); break;
      case 1: coadm::sim::load_world_config(file, multirotor); break;
      case 2: coadm::rl::load_train_config(file); break;
      case 3: coadm::planners::make_apfcp(file); break;
      case 4: coadm::planners::make_appatt(file); break;
      case 5: coadm::planners::make_orca(file); break;
      default: coadm::planners::make_pico(file); break;
    }
  });
  return 0;
}
