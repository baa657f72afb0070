#include "core/yaml.hpp"

#include <set>

#include <cmath>
#include <filesystem>
#include <fmt/format.h>

namespace coadm {

YamlMap YamlMap::load(const std::string& file) {
  if (!std::filesystem::is_regular_file(file)) {
    throw ConfigError(file, "(file)", "", "config file not found");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, "(file)", "", std::string("YAML syntax error: ") + e.what());
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(file, "(root)", "", "expected a map of keys");
  return YamlMap(root, file, "");
}

YamlMap YamlMap::parse(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, "(text)", "", std::string("YAML syntax error: ") + e.what());
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(file, "(root)", "", "expected a map of keys");
  return YamlMap(root, file, "");
}

YamlMap::YamlMap(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {
  // yaml-cpp keeps both entries of a key given twice and looks up the first:
  // the second would be silently ignored, so refuse it.
  if (!node_.IsMap()) return;
  std::set<std::string> seen;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) {
      // A complex key (`? [a, b]`, `? {k: v}`) names no setting.
      YAML::Emitter em;
      em << YAML::Flow << kv.first;
      throw ConfigError(file_, key_path("(key)"), em.c_str(), "a key must be a plain name");
    }
    const std::string k = kv.first.as<std::string>();
    if (!seen.insert(k).second) {
      YAML::Emitter em;
      em << YAML::Flow << kv.second;
      throw ConfigError(file_, key_path(k), em.c_str(), "key given twice (only one value can apply)");
    }
  }
}

std::string YamlMap::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

bool YamlMap::has(const std::string& key) const {
  used_.insert(key);
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

void YamlMap::fail(const std::string& key, const std::string& why) const {
  std::string value;
  if (node_.IsMap() && node_[key].IsDefined()) {
    YAML::Emitter em;
    em << YAML::Flow << node_[key];
    value = em.c_str();
  }
  throw ConfigError(file_, key_path(key), value, why);
}

std::string YamlMap::scalar_text(const std::string& key) const {
  const YAML::Node n = node_[key];
  if (!n.IsScalar()) fail(key, "expected a single value");
  return n.Scalar();
}

double YamlMap::read_number(const std::string& key) const {
  const std::string s = scalar_text(key);
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    fail(key, "expected a finite number");
  }
}

void YamlMap::get(const std::string& key, double& out, AnyValue) {
  if (has(key)) out = read_number(key);
}
void YamlMap::get(const std::string& key, double& out, Positive p) {
  if (!has(key)) return;
  out = read_number(key);
  if (!(out > 0)) fail(key, "must be positive");
  if (!(out <= p.max)) fail(key, fmt::format("must be at most {}", p.max));
}
void YamlMap::get(const std::string& key, double& out, NonNegative p) {
  if (!has(key)) return;
  out = read_number(key);
  if (!(out >= 0)) fail(key, "must be non-negative");
  if (!(out <= p.max)) fail(key, fmt::format("must be at most {}", p.max));
}
void YamlMap::get(const std::string& key, double& out, Range r) {
  if (!has(key)) return;
  out = read_number(key);
  if (!(out >= r.lo && out <= r.hi)) fail(key, fmt::format("must be in [{}, {}]", r.lo, r.hi));
}
void YamlMap::get(const std::string& key, int& out, Range r) {
  if (!has(key)) return;
  const double v = read_number(key);
  if (v != std::floor(v)) fail(key, "expected an integer");
  if (!(v >= r.lo && v <= r.hi)) fail(key, fmt::format("must be in [{}, {}]", r.lo, r.hi));
  out = static_cast<int>(v);
}
void YamlMap::get(const std::string& key, uint64_t& out) {
  if (!has(key)) return;
  const std::string s = scalar_text(key);
  try {
    size_t used = 0;
    if (!s.empty() && s[0] == '-') throw std::invalid_argument(s);
    const unsigned long long v = std::stoull(s, &used);
    if (used != s.size()) throw std::invalid_argument(s);
    out = v;
  } catch (const std::exception&) {
    fail(key, "expected a non-negative integer");
  }
}
void YamlMap::get(const std::string& key, bool& out) {
  if (!has(key)) return;
  const std::string s = scalar_text(key);
  if (s == "true" || s == "yes" || s == "on") {
    out = true;
  } else if (s == "false" || s == "no" || s == "off") {
    out = false;
  } else {
    fail(key, "expected true or false");
  }
}
void YamlMap::get(const std::string& key, std::string& out) {
  if (has(key)) out = scalar_text(key);
}
void YamlMap::get_choice(const std::string& key, std::string& out,
                         const std::vector<std::string>& choices) {
  if (!has(key)) return;
  const std::string s = scalar_text(key);
  for (const auto& c : choices) {
    if (s == c) {
      out = s;
      return;
    }
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "expected one of: " + list);
}

std::vector<double> YamlMap::get_vector(const std::string& key) {
  std::vector<double> v;
  if (!has(key)) return v;
  const YAML::Node n = node_[key];
  if (!n.IsSequence()) fail(key, "expected a list of numbers");
  for (const auto& e : n) {
    try {
      if (!e.IsScalar()) throw std::invalid_argument("");
      size_t used = 0;
      const std::string s = e.Scalar();
      const double x = std::stod(s, &used);
      if (used != s.size() || !std::isfinite(x)) throw std::invalid_argument(s);
      v.push_back(x);
    } catch (const std::exception&) {
      fail(key, "expected a list of finite numbers");
    }
  }
  return v;
}

YamlMap YamlMap::child(const std::string& key) {
  if (!has(key)) return YamlMap(YAML::Node(YAML::NodeType::Map), file_, key_path(key));
  const YAML::Node n = node_[key];
  if (!n.IsMap()) fail(key, "expected a map of keys");
  return YamlMap(n, file_, key_path(key));
}

std::vector<YamlMap> YamlMap::child_list(const std::string& key) {
  std::vector<YamlMap> out;
  if (!has(key)) return out;
  const YAML::Node n = node_[key];
  if (!n.IsSequence()) fail(key, "expected a list");
  for (size_t i = 0; i < n.size(); ++i) {
    const std::string p = key_path(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) throw ConfigError(file_, p, "", "expected a map of keys");
    out.emplace_back(n[i], file_, p);
  }
  return out;
}

void YamlMap::finish() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (!used_.count(k)) {
      YAML::Emitter em;
      em << YAML::Flow << kv.second;
      throw ConfigError(file_, key_path(k), em.c_str(), "unknown key");
    }
  }
}

}  // namespace coadm
