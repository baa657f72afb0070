// FNV-1a 64 of a byte string: the checksum of actor/checkpoint bundle sections
// and the content fingerprint of files an evaluation run depends on. Not a
// cryptographic hash.
#pragma once

#include <cstdint>
#include <string_view>

namespace coadm {

inline uint64_t fnv1a(std::string_view bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace coadm
