// An actor file (actor.pt, a shipped model): the bundle container
// (rl::Bundle::parse) and the actor in it (rl::ActorModel::from_bundle), the
// path `coadm eval --policy` and `coadm fly` take.
#include "fuzz.hpp"
#include "rl/actor_model.hpp"
#include "rl/bundle.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  coadm::fuzz::refused_or_valid([&] {
    const coadm::rl::Bundle b = coadm::rl::Bundle::parse(std::string(coadm::fuzz::bytes(data, size)), "fuzz input");
    coadm::rl::ActorModel::from_bundle(b, "fuzz input");
  });
  return 0;
}
