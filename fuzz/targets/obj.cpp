// An OBJ mesh (a scenario's mesh obstacles).
#include "fuzz.hpp"
#include "geometry/geometry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& file = coadm::fuzz::scratch_file(coadm::fuzz::bytes(data, size), ".obj");
  coadm::fuzz::refused_or_valid([&] { coadm::geom::load_obj(file); });
  return 0;
}
