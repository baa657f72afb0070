// What `coadm view` shows: trajectory files gathered from a path, read,
// measured and packed for the viewer page (viewer/src/data.js reads it).
//
// Data (JSON): format "coadm-view", version 1; episodes, each with its file,
// method, airframe, obstacle count, scenario seed, the trajectory's header,
// its metrics (metrics::to_json) and the frames as base64 float32 arrays
// (time: n_frames; state: n_frames x n_uav x kViewStateFields: x y z roll
// pitch yaw status speed); groups, the episodes flown on one scenario
// (airframe, scenario type, obstacle count, seed), so several methods on the
// same seed replay side by side; errors, the files that could not be read
// with the reason.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace coadm::view {

inline constexpr int kViewStateFields = 8;
inline constexpr int kViewDataVersion = 1;

// The .ctraj files PATH names: the file itself, or every .ctraj under the
// folder (an evaluation's trajectories/, a sim's output, a run), sorted.
// Throws UserError when PATH does not exist or holds none.
std::vector<std::string> trajectory_files(const std::string& path);

// The method that flew a file, from its name: `coadm eval` writes
// METHOD_AIRFRAME_OBSTACLES_EPISODE.ctraj; other names give the folder's name.
std::string method_of(const std::string& file);

struct ViewData {
  nlohmann::json json;
  int episodes = 0, groups = 0;
  std::vector<std::string> errors;  // "FILE: why", one per unreadable file
};

// Reads and measures every file; a file that fails goes to errors (and the
// page's error list) and the others are shown. max_frames > 0 thins each
// episode's frames evenly to at most that many (the last frame kept).
ViewData build_view_data(const std::vector<std::string>& files, size_t max_frames = 0);

std::string base64(const void* data, size_t bytes);
// Standard base64 (with padding) to bytes; throws UserError on other characters.
std::string unbase64(const std::string& text);

}  // namespace coadm::view
