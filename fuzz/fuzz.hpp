// What every fuzz target shares: the rule they check, and a scratch file for
// the decoders that read from a path.
//
// The rule (issue 23): any input either decodes to a valid value or is
// refused with a clear message (UserError and its ConfigError). Anything else
// escaping a decoder (std::bad_alloc from an unbounded size, an InternalError,
// a std::out_of_range from an unchecked index, a crash or undefined
// behaviour under the sanitizers) is a finding: the target aborts so that
// libFuzzer keeps the input.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <string_view>
#include <typeinfo>

#include "core/error.hpp"
#include "rl/sequence.hpp"

namespace coadm::fuzz {

// Inputs refused so far in this process (the standalone runner reports it).
inline long& refusals() {
  static long n = 0;
  return n;
}

template <class F>
void refused_or_valid(F&& decode) {
  try {
    decode();
  } catch (const UserError&) {
    ++refusals();  // a clear refusal: what the rule asks for
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: the decoder let %s through: %s\n", typeid(e).name(), e.what());
    std::abort();
  }
}

// The input as a file named with `suffix` (the loaders look at extensions),
// one per process, rewritten for every input.
inline const std::string& scratch_file(std::string_view data, const char* suffix) {
  static const std::string path = [&] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/coadm_fuzz_" + std::to_string(::getpid()) + suffix;
  }();
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(data.data(), static_cast<std::streamsize>(data.size()));
  return path;
}

// The item layout of the experience target's run (3 UAVs, 2 rays), which
// its seeds (make_seeds.cpp) are written for.
inline rl::SequenceLayout experience_layout() {
  rl::SequenceLayout L;
  L.n = 3;
  L.obs_dim = 5;
  L.state_dim = 4;
  L.hidden = 6;
  L.burn_in = 2;
  L.length = 3;
  L.rays = 2;
  return L;
}

inline std::string_view bytes(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace coadm::fuzz
