// coadm view: replay trajectories in 3-D in the browser. Serves the viewer
// on 127.0.0.1, writes it as one self-contained HTML file, or renders frames
// (and a video, where ffmpeg is installed) headlessly with Chromium.
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <regex>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/files.hpp"
#include "core/process.hpp"
#include "core/progress.hpp"
#include "view/headless.hpp"
#include "view/local_server.hpp"
#include "view/page.hpp"
#include "view/viewer_data.hpp"

namespace coadm::cli {

namespace fs = std::filesystem;

namespace {

struct ViewOptions {
  std::string path;
  int port = 8765;
  std::string out, frames, video;
  double fps = 2.0;
  std::vector<double> at;  // render these times only
  std::string size = "1280x720";
  int group = 0;
  std::string mode = "overlay", follow = "free";
  size_t max_frames = 0;
  std::string browser;
};

// A program on PATH (or an absolute path), empty when absent.
std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos) return fs::exists(name) ? name : std::string();
  const char* path = std::getenv("PATH");
  std::string p = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= p.size()) {
    const size_t end = std::min(p.find(':', start), p.size());
    const fs::path candidate = fs::path(p.substr(start, end - start)) / name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    start = end + 1;
  }
  return {};
}

// file:// URL of an absolute path, percent-encoded (a folder named "a b#1" stays one path).
std::string file_url(const fs::path& path) {
  std::string url = "file://";
  for (unsigned char c : path.string()) {
    const bool plain = std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~';
    url += plain ? std::string(1, static_cast<char>(c)) : fmt::format("%{:02X}", c);
  }
  return url;
}

std::string browser_program(const ViewOptions& o) {
  if (!o.browser.empty()) {
    const std::string b = find_program(o.browser);
    if (b.empty()) throw UserError(fmt::format("--browser {}: not found", o.browser));
    return b;
  }
  if (const char* env = std::getenv("COADM_CHROMIUM"); env && *env) return env;
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    if (std::string b = find_program(name); !b.empty()) return b;
  }
  throw UserError("--frames and --video render with Chromium, which is not installed "
                  "(Debian: apt-get install chromium; or name one with --browser)");
}

// Renders the page at each time of the group to DIR/frame_NNNN.png.
int render_frames(const ViewOptions& o, const view::ViewData& data, const fs::path& dir) {
  const nlohmann::json& groups = data.json["groups"];
  if (o.group < 0 || o.group >= static_cast<int>(groups.size())) {
    throw UserError(fmt::format("--group {}: the trajectories form {} scenario groups (0 to {})", o.group,
                                groups.size(), groups.size() - 1));
  }
  std::smatch m;
  static const std::regex size_re(R"(^(\d{2,5})x(\d{2,5})$)");
  if (!std::regex_match(o.size, m, size_re)) throw UserError(fmt::format("--size '{}': WIDTHxHEIGHT, e.g. 1280x720", o.size));
  const int w = std::stoi(m[1].str()), h = std::stoi(m[2].str());
  if (w < 64 || h < 64 || w > 7680 || h > 4320) throw UserError(fmt::format("--size '{}': 64x64 to 7680x4320", o.size));
  double duration = 0;
  for (const auto& id : groups[static_cast<size_t>(o.group)]["episodes"]) {
    duration = std::max(duration, data.json["episodes"][id.get<size_t>()]["duration_s"].get<double>());
  }
  const std::string browser = browser_program(o);
  ensure_directory(dir);
  const fs::path page = dir / ".view.html";
  write_text_atomic(page, view::inline_page(data.json.dump()));
  std::vector<double> times = o.at;
  for (double t : times) {
    if (!(t >= 0 && t <= duration)) {
      throw UserError(fmt::format("--at {}: the group's flight lasts {:.1f} s", t, duration));
    }
  }
  if (times.empty()) {
    const int count = std::max(1, static_cast<int>(std::floor(duration * o.fps + 1e-9)) + 1);
    for (int k = 0; k < count; ++k) times.push_back(std::min(duration, k / o.fps));
  }
  const int n = static_cast<int>(times.size());
  int written = 0;
  // The page goes with the frames' run, rendered or not.
  struct RemovePage {
    fs::path p;
    ~RemovePage() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } remove_page{page};
  {
    view::HeadlessBrowser b(browser, w, h, dir / ".chromium-profile");
    b.open_viewer(fmt::format("{}#group={}&t=0&mode={}&follow={}&ui=0", file_url(fs::absolute(page)), o.group,
                              o.mode, o.follow));
    Progress progress("view: frames", static_cast<uint64_t>(n), "frames");
    for (int k = 0; k < n; ++k) {
      const double t = times[static_cast<size_t>(k)];
      b.evaluate(fmt::format("window.coadmViewer.setTime({:.6f})", t));
      const std::string png = b.screenshot_png();
      if (png.size() < 8 || png.compare(1, 3, "PNG") != 0) {
        throw UserError(fmt::format("{} returned no picture for frame {}", browser, k));
      }
      write_text_atomic(dir / fmt::format("frame_{:04d}.png", k), png);
      ++written;
      progress.update(static_cast<uint64_t>(written), fmt::format("t = {:.1f} s", t));
    }
    progress.finish();
  }
  return written;
}

void run_view(const ViewOptions& o) {
  if (!(o.fps > 0 && o.fps <= 60)) throw UserError(fmt::format("--fps {}: 0 to 60 frames per second", o.fps));
  if (o.mode != "overlay" && o.mode != "side") throw UserError(fmt::format("--mode '{}': overlay or side", o.mode));
  static const std::regex follow_re(R"(^(free|swarm|\d{1,3})$)");
  if (!std::regex_match(o.follow, follow_re)) {
    throw UserError(fmt::format("--follow '{}': free, swarm or a UAV's index", o.follow));
  }
  const std::vector<std::string> files = view::trajectory_files(o.path);
  const view::ViewData data = view::build_view_data(files, o.max_frames);
  for (const std::string& e : data.errors) spdlog::warn("view: {}", e);
  if (data.episodes == 0) {
    throw UserError(files.size() == 1 ? data.errors.front()
                                      : fmt::format("{}: none of its {} trajectory files could be read (first: {})",
                                                    o.path, files.size(), data.errors.front()));
  }
  fmt::print("view: {} episodes in {} scenario groups from {}{}\n", data.episodes, data.groups, o.path,
             data.errors.empty() ? "" : fmt::format(" ({} files unreadable, listed on the page)", data.errors.size()));
  bool done = false;  // a file or frames were asked for: no server
  if (!o.out.empty()) {
    write_text_atomic(o.out, view::inline_page(data.json.dump()));
    fmt::print("view: wrote {} (self-contained; open it in a browser)\n", o.out);
    done = true;
  }
  if (!o.frames.empty() || !o.video.empty()) {
    const fs::path dir = !o.frames.empty() ? fs::path(o.frames) : fs::path(o.video + ".frames");
    std::string ffmpeg;
    if (!o.video.empty()) {
      ffmpeg = find_program("ffmpeg");
      if (ffmpeg.empty()) throw UserError("--video needs ffmpeg (Debian: apt-get install ffmpeg); --frames DIR writes PNGs without it");
    }
    const int n = render_frames(o, data, dir);
    fmt::print("view: wrote {} frames to {}\n", n, dir.string());
    if (!ffmpeg.empty()) {
      const ExitStatus st = run_child({ffmpeg, "-y", "-loglevel", "error", "-framerate", fmt::format("{}", o.fps), "-i",
                                       (dir / "frame_%04d.png").string(), "-pix_fmt", "yuv420p", "-vf",
                                       "pad=ceil(iw/2)*2:ceil(ih/2)*2", o.video});
      if (!st.ok()) throw UserError(fmt::format("ffmpeg could not write {} ({})", o.video, st.describe()));
      fmt::print("view: wrote {}\n", o.video);
    }
    done = true;
  }
  if (done) return;
  view::LocalServer server(o.port, {{"/", {"text/html; charset=utf-8", view::served_page()}},
                                    {"/viewer.js", {"text/javascript; charset=utf-8", std::string(view::viewer_script())}},
                                    {"/data.json", {"application/json", data.json.dump()}}});
  StopSignals stop;
  fmt::print("view: serving on http://127.0.0.1:{}/ (loopback only; Ctrl-C stops)\n", server.port());
  std::fflush(stdout);
  server.serve(stop.flag());
  fmt::print("view: stopped after {} requests\n", server.answered());
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* cmd = app.add_subcommand(
      "view", "replay trajectories in 3-D in the browser (served on 127.0.0.1, one HTML file, or frames)");
  cmd->add_option("path", o->path,
                  "a trajectory file (.ctraj), or a folder holding them: an evaluation's trajectories/, "
                  "a sim's output, a run")
      ->required();
  cmd->add_option("--port", o->port, "serve on 127.0.0.1:PORT (0: a free port)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "write one self-contained HTML file instead of serving (works offline)");
  cmd->add_option("--frames", o->frames, "render PNG frames of one scenario group headlessly into DIR (Chromium)");
  cmd->add_option("--video", o->video, "render a video FILE (.mp4, .webm; needs ffmpeg) of one scenario group");
  cmd->add_option("--fps", o->fps, "frames per second of replay time for --frames and --video")->capture_default_str();
  cmd->add_option("--at", o->at, "render only these replay times [s] (with --frames), e.g. --at 12.5 20");
  cmd->add_option("--size", o->size, "frame size WIDTHxHEIGHT for --frames and --video")->capture_default_str();
  cmd->add_option("--group", o->group, "scenario group to render (index in the page's list)")->capture_default_str();
  cmd->add_option("--mode", o->mode, "methods of a group: overlay or side (by side)")->capture_default_str();
  cmd->add_option("--follow", o->follow, "camera for rendered frames: free, swarm or a UAV's index")
      ->capture_default_str();
  cmd->add_option("--max-frames", o->max_frames, "thin each episode to at most N frames (0: all)")
      ->capture_default_str();
  cmd->add_option("--browser", o->browser, "Chromium to render with (default: chromium on PATH, $COADM_CHROMIUM)");
  cmd->callback([o] { run_view(*o); });
}

}  // namespace coadm::cli
