#include "view/viewer_data.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <tuple>

#include "core/error.hpp"
#include "metrics/metrics.hpp"
#include "sim/trajectory.hpp"

namespace coadm::view {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<std::string> trajectory_files(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw UserError(fmt::format("{}: no such file or folder", path));
  if (fs::is_regular_file(st)) return {path};
  if (!fs::is_directory(st)) throw UserError(fmt::format("{}: neither a trajectory file nor a folder", path));
  std::vector<std::string> files;
  for (auto it = fs::recursive_directory_iterator(path, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec) && it->path().extension() == ".ctraj") files.push_back(it->path().string());
  }
  if (ec) throw UserError(fmt::format("{}: cannot list the folder: {}", path, ec.message()));
  if (files.empty()) {
    // A training run keeps its actor, not trajectories: say how to fly it.
    if (fs::exists(fs::path(path) / "actor.pt")) {
      throw UserError(fmt::format(
          "{}: a training run keeps no trajectory files (.ctraj); fly its actor and view that: coadm eval "
          "--method coadm --policy {}/actor.pt --save-trajectories --out {}/eval (--method as its run.json "
          "says), then coadm view {}/eval",
          path, path, path, path));
    }
    throw UserError(fmt::format("{}: no trajectory files (.ctraj) in it; `coadm eval --save-trajectories` "
                                "or `coadm sim` write them",
                                path));
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string method_of(const std::string& file) {
  static const std::regex eval_name(R"(^(.+)_(multirotor|fixedwing|[A-Za-z0-9.\-]+)_(\d+)_(\d+)$)");
  const fs::path p(file);
  std::smatch m;
  const std::string stem = p.stem().string();
  if (std::regex_match(stem, m, eval_name)) return m[1].str();
  const std::string parent = p.parent_path().filename().string();
  if (parent == "trajectories") {
    const std::string up = p.parent_path().parent_path().filename().string();
    if (!up.empty()) return up;
  }
  return parent.empty() ? std::string("episode") : parent;
}

std::string base64(const void* data, size_t bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((bytes + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes; i += 3) {
    const uint32_t v = (uint32_t{b[i]} << 16) | (uint32_t{b[i + 1]} << 8) | b[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes) {
    uint32_t v = uint32_t{b[i]} << 16;
    if (i + 1 < bytes) v |= uint32_t{b[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string unbase64(const std::string& text) {
  std::string out;
  out.reserve(text.size() / 4 * 3);
  uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    int v;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    else if (c == '=') break;
    else throw UserError("base64: unexpected character");
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  return out;
}

namespace {

// The frames to keep: all, or at most max_frames evenly spaced with the last.
std::vector<size_t> kept_frames(size_t n, size_t max_frames) {
  std::vector<size_t> k;
  if (max_frames == 0 || n <= max_frames) {
    for (size_t f = 0; f < n; ++f) k.push_back(f);
    return k;
  }
  for (size_t j = 0; j < max_frames; ++j) {
    k.push_back(static_cast<size_t>(std::llround(static_cast<double>(j) * static_cast<double>(n - 1) /
                                                 static_cast<double>(max_frames - 1))));
  }
  return k;
}

json episode_json(const std::string& file, const sim::Trajectory& t, size_t max_frames, int id) {
  const json& h = t.header;
  json e;
  e["id"] = id;
  e["file"] = file;
  e["method"] = method_of(file);
  e["airframe"] = h.at("airframe").value("type", "?");
  int n_obstacles = 0;
  for (const json& o : h.at("scenario").at("obstacles")) {
    if (!o.value("geofence", false)) ++n_obstacles;
  }
  e["obstacles"] = n_obstacles;
  e["scenario"] = h.at("scenario").value("type", "?");
  e["seed"] = h.at("scenario").value("seed", uint64_t{0});
  json header = h;
  header.erase("n_frames");
  e["header"] = std::move(header);
  json m = metrics::to_json(metrics::compute_episode(t), false);
  // NaN is not JSON: nlohmann writes null, which the page shows as a dash.
  e["metrics"] = std::move(m);
  const std::vector<size_t> frames = kept_frames(t.n_frames(), max_frames);
  std::vector<float> time, state;
  time.reserve(frames.size());
  state.reserve(frames.size() * static_cast<size_t>(t.n_uav) * kViewStateFields);
  for (size_t f : frames) {
    time.push_back(static_cast<float>(t.time[f]));
    for (int i = 0; i < t.n_uav; ++i) {
      const double* u = t.uav(f, i);
      const double speed = std::sqrt(u[3] * u[3] + u[4] * u[4] + u[5] * u[5]);
      for (double v : {u[0], u[1], u[2], u[6], u[7], u[8], u[16], speed}) state.push_back(static_cast<float>(v));
    }
  }
  e["duration_s"] = t.time.empty() ? 0.0 : t.time.back();
  e["n_uav"] = t.n_uav;
  e["n_frames"] = frames.size();
  e["time"] = base64(time.data(), time.size() * sizeof(float));
  e["state"] = base64(state.data(), state.size() * sizeof(float));
  return e;
}

}  // namespace

ViewData build_view_data(const std::vector<std::string>& files, size_t max_frames) {
  ViewData out;
  json episodes = json::array(), errors = json::array();
  // Group key: airframe, scenario type, obstacle count, seed (sorted by it).
  std::map<std::tuple<std::string, std::string, int, uint64_t>, std::vector<int>> groups;
  for (const std::string& f : files) {
    try {
      const sim::Trajectory t = sim::read_trajectory(f);
      json e = episode_json(f, t, max_frames, static_cast<int>(episodes.size()));
      groups[{e["airframe"].get<std::string>(), e["scenario"].get<std::string>(), e["obstacles"].get<int>(),
              e["seed"].get<uint64_t>()}]
          .push_back(e["id"].get<int>());
      episodes.push_back(std::move(e));
    } catch (const std::exception& ex) {  // UserError from the reader, json errors from an odd header
      // The reader's messages start with the file's name already.
      std::string why = ex.what();
      if (why.rfind(f + ": ", 0) == 0) why.erase(0, f.size() + 2);
      out.errors.push_back(fmt::format("{}: {}", f, why));
      errors.push_back({{"file", f}, {"message", why}});
    }
  }
  json gs = json::array();
  for (const auto& [key, ids] : groups) {
    const auto& [airframe, scenario, obstacles, seed] = key;
    std::string methods;
    for (int id : ids) methods += (methods.empty() ? "" : ", ") + episodes[static_cast<size_t>(id)]["method"].get<std::string>();
    gs.push_back({{"key", fmt::format("{}/{}/{}/{}", airframe, scenario, obstacles, seed)},
                  {"title", fmt::format("{} · {} · {} obstacles · seed {} — {}", airframe, scenario, obstacles, seed,
                                        methods)},
                  {"episodes", ids}});
  }
  out.episodes = static_cast<int>(episodes.size());
  out.groups = static_cast<int>(gs.size());
  out.json = {{"format", "coadm-view"},
              {"version", kViewDataVersion},
              {"episodes", std::move(episodes)},
              {"groups", std::move(gs)},
              {"errors", std::move(errors)}};
  return out;
}

}  // namespace coadm::view
