#include "sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fmt/format.h>

#include "core/error.hpp"
#include "core/files.hpp"

namespace coadm::sim {

using nlohmann::json;

namespace {

constexpr char kMagic[8] = {'C', 'O', 'A', 'D', 'M', 'T', 'R', 'J'};

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// The last `walls` obstacles are the geofence's walls ("geofence": true).
json obstacles_json(const geom::ObstacleField& f, size_t walls) {
  json out = json::array();
  for (size_t i = 0; i < f.size(); ++i) {
    const geom::Obstacle& o = f.obstacle(static_cast<int>(i));
    json e;
    e["shape"] = geom::to_string(o.kind);
    if (i + walls >= f.size()) e["geofence"] = true;
    e["threat_margin_m"] = o.threat_margin;
    const auto k = static_cast<size_t>(o.shape_index);
    switch (o.kind) {
      case geom::ShapeKind::kCylinder: {
        const auto& c = f.cylinders()[k];
        e["base"] = vec(c.base);
        e["radius_m"] = c.radius;
        e["height_m"] = c.height;
        break;
      }
      case geom::ShapeKind::kBox: {
        const auto& b = f.boxes()[k];
        e["center"] = vec(b.center);
        e["half_extent"] = vec(b.half_extent);
        e["yaw_rad"] = b.yaw;
        break;
      }
      case geom::ShapeKind::kSphere: {
        const auto& s = f.spheres()[k];
        e["center"] = vec(s.center);
        e["radius_m"] = s.radius;
        break;
      }
      case geom::ShapeKind::kMesh: {
        const auto& m = f.meshes()[k];
        json v = json::array(), t = json::array();
        for (const auto& p : m.vertices) v.push_back(vec(p));
        for (const auto& tri : m.triangles) t.push_back(json::array({tri[0], tri[1], tri[2]}));
        e["vertices"] = v;
        e["triangles"] = t;
        break;
      }
    }
    out.push_back(e);
  }
  return out;
}

}  // namespace

json episode_result(const World& w) {
  const WorldState& s = w.state();
  json r;
  r["end"] = to_string(s.end);
  r["time_s"] = s.time_s;
  json status = json::array(), cause = json::array(), done = json::array(), path = json::array(),
       straight = json::array();
  json crashes = json::object();
  for (int c = 1; c < kNumCrashCauses; ++c) crashes[to_string(static_cast<CrashCause>(c))] = 0;
  int n_done = 0, n_crashed = 0, n_timeout = 0;
  for (int i = 0; i < w.n_uav(); ++i) {
    // A UAV still flying when time ran out ends with cause "timeout".
    const bool timed_out = s.end == EpisodeEnd::kTimeout && s.status[i] == UavStatus::kFlying;
    n_timeout += timed_out;
    status.push_back(to_string(s.status[i]));
    cause.push_back(timed_out ? "timeout" : to_string(s.cause[i]));
    done.push_back(s.done_time_s[i]);
    path.push_back(s.path_length_m[i]);
    straight.push_back((w.final_goal(i) - (w.scenario().start + w.offsets()[static_cast<size_t>(i)])).norm());
    n_done += s.status[i] == UavStatus::kDone;
    if (s.status[i] == UavStatus::kCrashed) {
      ++n_crashed;
      crashes[to_string(s.cause[i])] = crashes[to_string(s.cause[i])].get<int>() + 1;
    }
  }
  r["success"] = s.end == EpisodeEnd::kSuccess;
  r["uavs_done"] = n_done;
  r["uavs_crashed"] = n_crashed;
  r["crashes"] = crashes;
  r["uavs_timed_out"] = n_timeout;
  r["status"] = status;
  r["cause"] = cause;
  r["done_time_s"] = done;
  r["path_length_m"] = path;
  r["straight_line_m"] = straight;
  r["bad_actions"] = s.bad_actions;
  return r;
}

void TrajectoryRecorder::on_reset(const World& w) {
  const EpisodeConfig& e = w.config().episode;
  every_ = std::max(1, static_cast<int>(std::lround(e.record_dt_s / e.decision_dt_s)));
  n_uav_ = w.n_uav();
  const size_t frames = static_cast<size_t>(e.time_limit_s / e.record_dt_s) + 4;
  time_.clear();
  data_.clear();
  time_.reserve(frames);
  data_.reserve(frames * static_cast<size_t>(n_uav_) * kTrajUavFields);
  last_decision_ = -1;
  push_frame(w);
}

void TrajectoryRecorder::on_decision(const World& w) {
  const WorldState& s = w.state();
  if (s.decision % every_ == 0 || w.episode_over()) push_frame(w);
}

void TrajectoryRecorder::push_frame(const World& w) {
  const WorldState& s = w.state();
  if (s.decision == last_decision_) return;
  last_decision_ = s.decision;
  time_.push_back(s.time_s);
  for (int i = 0; i < n_uav_; ++i) {
    const auto ui = static_cast<size_t>(i);
    for (int a = 0; a < 3; ++a) data_.push_back(s.pos[ui](a));
    for (int a = 0; a < 3; ++a) data_.push_back(s.vel[ui](a));
    for (int a = 0; a < 3; ++a) data_.push_back(s.rpy[ui](a));
    for (int a = 0; a < 3; ++a) data_.push_back(s.omega[ui](a));
    for (int a = 0; a < kActionDim; ++a) data_.push_back(s.action[ui * kActionDim + static_cast<size_t>(a)]);
    data_.push_back(static_cast<double>(s.status[ui]));
    data_.push_back(s.reward[ui]);
  }
}

Trajectory TrajectoryRecorder::trajectory(const World& w) const {
  Trajectory t;
  t.n_uav = n_uav_;
  t.time = time_;
  t.data = data_;
  const WorldConfig& c = w.config();
  const Scenario& sc = w.scenario();
  json h;
  h["format"] = "coadm-trajectory";
  h["version"] = kTrajVersion;
  h["n_uav"] = n_uav_;
  h["uav_fields"] = {"pos.x", "pos.y", "pos.z", "vel.x", "vel.y", "vel.z", "roll", "pitch", "yaw",
                     "rate.x", "rate.y", "rate.z", "action0", "action1", "action2", "action3",
                     "status", "reward"};
  h["airframe"] = {{"type", to_string(c.airframe.type)},
                   {"body_radius_m", c.airframe.body_radius()},
                   {"max_speed_mps", c.airframe.max_speed()},
                   {"max_altitude_m", c.airframe.max_altitude()}};
  h["episode"] = {{"sim_dt_s", c.episode.sim_dt_s},
                  {"decision_dt_s", c.episode.decision_dt_s},
                  {"record_dt_s", c.episode.record_dt_s},
                  {"time_limit_s", c.episode.time_limit_s}};
  json wps = json::array();
  for (const auto& p : sc.waypoints) wps.push_back(vec(p));
  h["scenario"] = {{"type", to_string(c.scenario.type)},
                   {"seed", sc.seed},
                   {"start", vec(sc.start)},
                   {"goal", vec(sc.goal)},
                   {"waypoints", wps},
                   {"heading_rad", sc.heading},
                   {"clear_radius_m", sc.clear_radius},
                   {"geofence_m", sc.geofence_m},
                   {"obstacles", obstacles_json(sc.field, sc.geofence_m > 0 ? 2 : 0)}};
  json offs = json::array(), goals = json::array();
  for (int i = 0; i < n_uav_; ++i) {
    offs.push_back(vec(w.offsets()[static_cast<size_t>(i)]));
    goals.push_back(vec(w.final_goal(i)));
  }
  h["formation"] = {{"shape", to_string(c.formation.shape)},
                    {"spacing_m", c.formation.spacing_m},
                    {"offsets", offs}};
  h["goals"] = goals;
  h["comm"] = {{"range_m", c.comm.range_m}};
  json ev = json::array();
  for (const UavEvent& e : w.state().events) {
    ev.push_back({{"t", e.time_s}, {"uav", e.uav}, {"status", to_string(e.status)},
                  {"cause", to_string(e.cause)}});
  }
  h["events"] = ev;
  h["result"] = episode_result(w);
  t.header = std::move(h);
  return t;
}

void write_trajectory(const std::string& path, const Trajectory& t) {
  json h = t.header;
  h["n_uav"] = t.n_uav;
  h["n_frames"] = t.n_frames();
  const std::string text = h.dump();
  COADM_CHECK(t.data.size() == t.n_frames() * static_cast<size_t>(t.n_uav) * kTrajUavFields,
              "trajectory data size does not match frames x uavs x fields");
  write_file_atomic(
      path,
      [&](std::ostream& os) {
        os.write(kMagic, 8);
        const uint32_t version = kTrajVersion;
        const uint64_t hlen = text.size();
        os.write(reinterpret_cast<const char*>(&version), sizeof(version));
        os.write(reinterpret_cast<const char*>(&hlen), sizeof(hlen));
        os.write(text.data(), static_cast<std::streamsize>(text.size()));
        const size_t per = 1 + static_cast<size_t>(t.n_uav) * kTrajUavFields;
        std::vector<double> frame(per);
        for (size_t f = 0; f < t.n_frames(); ++f) {
          frame[0] = t.time[f];
          std::memcpy(&frame[1], t.uav(f, 0), (per - 1) * sizeof(double));
          os.write(reinterpret_cast<const char*>(frame.data()),
                   static_cast<std::streamsize>(per * sizeof(double)));
        }
      },
      true);
}

namespace {

// What every reader of a trajectory (metrics, `coadm sim --info`, the
// viewer) relies on in its header, checked once here: a file either reads
// as a trajectory whose fields have their types and sizes, or is refused
// with the field named. Returns the reason, empty when the header is sound.
std::string header_problem(const json& h, int n) {
  auto is_vec3 = [](const json& v) {
    return v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() && v[2].is_number();
  };
  auto per_uav_vec3 = [&](const json& v) { return v.is_array() && v.size() == static_cast<size_t>(n) &&
                                                  std::all_of(v.begin(), v.end(), is_vec3); };
  auto count = [&](const json& v) { return v.is_number_integer() && v.get<int64_t>() >= 0 && v.get<int64_t>() <= n; };
  if (!h.is_object()) return "the header is not a JSON object";
  for (const char* key : {"airframe", "episode", "scenario", "formation", "result"}) {
    if (!h.contains(key) || !h[key].is_object()) return fmt::format("'{}' missing or not an object", key);
  }
  if (!h["formation"].contains("offsets") || !per_uav_vec3(h["formation"]["offsets"])) {
    return fmt::format("'formation.offsets' must hold {} points of 3 numbers", n);
  }
  if (!h.contains("goals") || !per_uav_vec3(h["goals"])) return fmt::format("'goals' must hold {} points of 3 numbers", n);
  if (!h.contains("events") || !h["events"].is_array()) return "'events' missing or not a list";
  const json& a = h["airframe"];
  if (!a.contains("type") || !a["type"].is_string()) return "'airframe.type' missing or not a string";
  if (!a.contains("max_speed_mps") || !a["max_speed_mps"].is_number() || !(a["max_speed_mps"].get<double>() > 0)) {
    return "'airframe.max_speed_mps' must be a positive number";
  }
  const json& e = h["episode"];
  if (!e.contains("record_dt_s") || !e["record_dt_s"].is_number() || !(e["record_dt_s"].get<double>() > 0)) {
    return "'episode.record_dt_s' must be a positive number";
  }
  const json& sc = h["scenario"];
  if (!sc.contains("type") || !sc["type"].is_string()) return "'scenario.type' missing or not a string";
  if (!sc.contains("seed") || !sc["seed"].is_number_unsigned()) return "'scenario.seed' must be a non-negative integer";
  if (!sc.contains("obstacles") || !sc["obstacles"].is_array() ||
      !std::all_of(sc["obstacles"].begin(), sc["obstacles"].end(), [](const json& o) { return o.is_object(); })) {
    return "'scenario.obstacles' must be a list of objects";
  }
  if (sc.contains("geofence_m") && !sc["geofence_m"].is_number()) return "'scenario.geofence_m' must be a number";
  const json& r = h["result"];
  static const std::vector<std::string> ends = {"success", "crash", "timeout", "stopped", "running"};
  if (!r.contains("end") || !r["end"].is_string() ||
      std::find(ends.begin(), ends.end(), r["end"].get<std::string>()) == ends.end()) {
    return "'result.end' must be one of success, crash, timeout, stopped, running";
  }
  if (!r.contains("success") || !r["success"].is_boolean()) return "'result.success' must be true or false";
  for (const char* key : {"uavs_done", "uavs_crashed"}) {
    if (!r.contains(key) || !count(r[key])) return fmt::format("'result.{}' must be a count from 0 to {}", key, n);
  }
  if (r.contains("uavs_timed_out") && !count(r["uavs_timed_out"])) {
    return fmt::format("'result.uavs_timed_out' must be a count from 0 to {}", n);
  }
  if (!r.contains("crashes") || !r["crashes"].is_object() ||
      !std::all_of(r["crashes"].begin(), r["crashes"].end(), [&](const json& c) { return count(c); })) {
    return "'result.crashes' must map causes to counts";
  }
  if (!r.contains("done_time_s") || !r["done_time_s"].is_array() || r["done_time_s"].size() != static_cast<size_t>(n) ||
      !std::all_of(r["done_time_s"].begin(), r["done_time_s"].end(), [](const json& t) { return t.is_number(); })) {
    return fmt::format("'result.done_time_s' must hold {} numbers", n);
  }
  return "";
}

}  // namespace

Trajectory read_trajectory(const std::string& path) {
  const std::string bytes = read_file(path);
  auto bad = [&](const std::string& why) -> UserError {
    return UserError(fmt::format("{}: not a valid COADM trajectory file: {}", path, why));
  };
  if (bytes.size() < 20 || std::memcmp(bytes.data(), kMagic, 8) != 0) throw bad("bad magic (expected COADMTRJ)");
  uint32_t version;
  uint64_t hlen;
  std::memcpy(&version, bytes.data() + 8, 4);
  std::memcpy(&hlen, bytes.data() + 12, 8);
  if (version != kTrajVersion) {
    throw bad(fmt::format("format version {} (this build reads version {})", version, kTrajVersion));
  }
  if (hlen > bytes.size() - 20) throw bad("header length runs past the end of the file");
  Trajectory t;
  try {
    t.header = json::parse(bytes.substr(20, hlen));
    if (!t.header.is_object() || !t.header.contains("n_uav") || !t.header["n_uav"].is_number_integer() ||
        t.header["n_uav"].get<int64_t>() <= 0 || t.header["n_uav"].get<int64_t>() > 4096) {
      throw bad("'n_uav' must be a whole number from 1 to 4096");
    }
    t.n_uav = t.header["n_uav"].get<int>();
    if (!t.header.contains("n_frames") || !t.header["n_frames"].is_number_unsigned() ||
        t.header["n_frames"].get<uint64_t>() == 0) {
      throw bad("'n_frames' must be a whole number of at least 1 (the start of the episode)");
    }
    const uint64_t frames = t.header["n_frames"].get<uint64_t>();
    const size_t per = 1 + static_cast<size_t>(t.n_uav) * kTrajUavFields;
    const size_t have = bytes.size() - 20 - hlen;
    if (have % (per * sizeof(double)) != 0 || have / (per * sizeof(double)) != frames) {
      throw bad(fmt::format("frame block has {} bytes, {} whole frames of {} UAVs; the header says {} frames "
                            "(truncated?)",
                            have, have / (per * sizeof(double)), t.n_uav, frames));
    }
    if (const std::string why = header_problem(t.header, t.n_uav); !why.empty()) throw bad(why);
    t.time.resize(frames);
    t.data.resize(frames * (per - 1));
    const char* p = bytes.data() + 20 + hlen;
    for (size_t f = 0; f < frames; ++f) {
      std::memcpy(&t.time[f], p, sizeof(double));
      std::memcpy(&t.data[f * (per - 1)], p + sizeof(double), (per - 1) * sizeof(double));
      p += per * sizeof(double);
      if (!std::isfinite(t.time[f]) || (f > 0 && t.time[f] < t.time[f - 1])) {
        throw bad(fmt::format("frame {}: time {} is not finite or runs backwards", f, t.time[f]));
      }
      for (int i = 0; i < t.n_uav; ++i) {
        const double* u = t.uav(f, i);
        for (int k = 0; k < 6; ++k) {  // position and velocity: what the metrics measure
          if (!std::isfinite(u[k])) throw bad(fmt::format("frame {}, UAV {}: field {} is not finite", f, i, k));
        }
        if (u[16] != 0.0 && u[16] != 1.0 && u[16] != 2.0) {
          throw bad(fmt::format("frame {}, UAV {}: status {} (expected 0 flying, 1 done, 2 crashed)", f, i, u[16]));
        }
      }
    }
  } catch (const json::exception& e) {
    throw bad(std::string("header: ") + e.what());
  }
  return t;
}

}  // namespace coadm::sim
