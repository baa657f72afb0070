// The cloud's and the edges' control messages: a published actor
// (decode_policy), the run's spec an edge collects by (decode_spec) and an
// edge's status (decode_status). The first byte picks the decoder.
#include "edgecloud/wire.hpp"
#include "fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view in = coadm::fuzz::bytes(data + 1, size - 1);
  coadm::fuzz::refused_or_valid([&] {
    switch (data[0] % 3) {
      case 0: coadm::edgecloud::decode_policy(in, "fuzz"); break;
      case 1: coadm::edgecloud::decode_spec(in, "fuzz"); break;
      default: coadm::edgecloud::decode_status(in); break;
    }
  });
  return 0;
}
