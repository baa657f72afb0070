// A small binary container of named sections, used for the exported actor
// (actor.pt) and training checkpoints. Torch-free, so the onboard module and
// the evaluation harness read actor files without libtorch.
//
// Layout (little-endian):
//   magic "COADMBND" (8 bytes), format version u32 = 1, kind (u32 length +
//   bytes, e.g. "actor" or "checkpoint"), section count u32, then per section:
//   name (u32 length + bytes), data (u64 length + bytes), FNV-1a 64 of data (u64).
// A truncated, corrupted or foreign file is rejected with the file named.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace coadm::rl {

struct Bundle {
  std::string kind;
  std::map<std::string, std::string> sections;

  bool has(const std::string& name) const { return sections.count(name) != 0; }
  // Throws UserError naming `origin` and the section when it is missing.
  const std::string& at(const std::string& name, const std::string& origin) const;

  std::string serialize() const;
  // origin names the data in messages (a file path or "network message").
  static Bundle parse(const std::string& bytes, const std::string& origin);
  // Atomic write (temporary + rename) and read; errors name the path.
  void write(const std::filesystem::path& path) const;
  static Bundle read(const std::filesystem::path& path, const std::string& expect_kind);
};

}  // namespace coadm::rl
