// Typed, validated reading of YAML config maps. Every error names the file,
// the full key path and the value:
//
//   YamlMap m = YamlMap::load("configs/airframes/multirotor.yaml");
//   m.get("mass_kg", params.mass_kg, Positive{});
//   YamlMap motors = m.child("motor");
//   ...
//   m.finish();   // rejects keys that were never read (typos, stale keys)
//
// Keys that are absent keep the struct's default value.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace coadm {

// Range checks applied by YamlMap::get.
struct AnyValue {};
struct Positive {       // 0 < v <= max
  double max = std::numeric_limits<double>::infinity();
};
struct NonNegative {    // 0 <= v <= max
  double max = std::numeric_limits<double>::infinity();
};
struct Range {          // lo <= v <= hi
  double lo, hi;
};

class YamlMap {
 public:
  // Parses a file; a missing file or a syntax error throws ConfigError.
  static YamlMap load(const std::string& file);
  // Parses YAML text (file is only used in messages).
  static YamlMap parse(const std::string& text, const std::string& file);

  YamlMap(YAML::Node node, std::string file, std::string path);

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  bool has(const std::string& key) const;
  std::string key_path(const std::string& key) const;

  void get(const std::string& key, double& out, AnyValue = {});
  void get(const std::string& key, double& out, Positive);
  void get(const std::string& key, double& out, NonNegative);
  void get(const std::string& key, double& out, Range r);
  void get(const std::string& key, int& out, Range r = {-1e18, 1e18});
  void get(const std::string& key, uint64_t& out);
  void get(const std::string& key, bool& out);
  void get(const std::string& key, std::string& out);
  // One of a fixed set of spellings.
  void get_choice(const std::string& key, std::string& out, const std::vector<std::string>& choices);
  template <size_t N>
  void get(const std::string& key, std::array<double, N>& out) {
    if (!has(key)) return;
    auto v = get_vector(key);
    if (v.size() != N) fail(key, "expected a list of " + std::to_string(N) + " numbers");
    for (size_t i = 0; i < N; ++i) out[i] = v[i];
  }
  std::vector<double> get_vector(const std::string& key);

  // A nested map; missing keys give an empty map (all defaults).
  YamlMap child(const std::string& key);
  // A list of maps (missing -> empty).
  std::vector<YamlMap> child_list(const std::string& key);

  // Throws ConfigError for the first key of this map that was never read.
  // Child maps check themselves when their finish() is called.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& why) const;

  // The parsed map itself (for loaders that layer files before reading keys).
  const YAML::Node& node() const { return node_; }

 private:
  const YAML::Node* find(const std::string& key) const;
  double read_number(const std::string& key) const;
  std::string scalar_text(const std::string& key) const;

  YAML::Node node_;
  std::string file_, path_;
  mutable std::set<std::string> used_;
};

}  // namespace coadm
