#include "view/headless.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "view/viewer_data.hpp"

namespace coadm::view {

namespace fs = std::filesystem;
using nlohmann::json;
using std::chrono::milliseconds;

namespace {
constexpr milliseconds kAnswerTimeout{60000};
}

HeadlessBrowser::HeadlessBrowser(const std::string& program, int width, int height, const fs::path& profile)
    : program_(program), profile_(profile) {
  int in[2], out[2];  // in: we write, the browser reads (its fd 3); out: the other way (its fd 4)
  if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0) {
    throw UserError(fmt::format("cannot open pipes for {}: {}", program, std::strerror(errno)));
  }
  std::vector<std::string> args = {program,
                                   "--headless",
                                   "--no-sandbox",
                                   "--remote-debugging-pipe",
                                   "--use-angle=swiftshader",
                                   "--enable-unsafe-swiftshader",
                                   "--hide-scrollbars",
                                   "--mute-audio",
                                   "--no-first-run",
                                   "--disable-background-networking",
                                   "--disable-component-update",
                                   "--disable-sync",
                                   "--disable-extensions",
                                   "--user-data-dir=" + profile.string(),
                                   fmt::format("--window-size={},{}", width, height),
                                   "about:blank"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw UserError(fmt::format("cannot start {}: {}", program, std::strerror(errno)));
  if (pid == 0) {
    // Move both ends above 3 and 4 first, then onto them (without CLOEXEC).
    const int r = ::fcntl(in[0], F_DUPFD, 10), w = ::fcntl(out[1], F_DUPFD, 10);
    ::dup2(r, 3);
    ::dup2(w, 4);
    const int devnull = ::open("/dev/null", O_RDWR);
    ::dup2(devnull, 0);
    ::dup2(devnull, 1);
    ::dup2(devnull, 2);
    ::execv(program.c_str(), argv.data());
    ::_exit(127);
  }
  pid_ = pid;
  ::close(in[0]);
  ::close(out[1]);
  to_ = in[1];
  from_ = out[0];
  // The page target the browser opened, and a session attached to it.
  const json targets = call("Target.getTargets", json::object(), false);
  std::string target;
  for (const json& t : targets.value("targetInfos", json::array())) {
    if (t.value("type", "") == "page") target = t.value("targetId", "");
  }
  if (target.empty()) target = call("Target.createTarget", {{"url", "about:blank"}}, false).value("targetId", "");
  session_ = call("Target.attachToTarget", {{"targetId", target}, {"flatten", true}}, false).value("sessionId", "");
  if (session_.empty()) throw UserError(fmt::format("{}: no page to render in", program));
  call("Page.enable", json::object());
  call("Emulation.setDeviceMetricsOverride",
       {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", false}});
}

HeadlessBrowser::~HeadlessBrowser() {
  if (pid_ > 0) {
    try {
      call("Browser.close", json::object(), false);
    } catch (const std::exception&) {  // it may have gone already
    }
    for (int k = 0; k < 50; ++k) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(milliseconds(100));
    }
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  if (to_ >= 0) ::close(to_);
  if (from_ >= 0) ::close(from_);
  std::error_code ec;
  fs::remove_all(profile_, ec);
}

json HeadlessBrowser::next_message(milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const size_t nul = pending_.find('\0');
    if (nul != std::string::npos) {
      const std::string text = pending_.substr(0, nul);
      pending_.erase(0, nul + 1);
      json m = json::parse(text, nullptr, false);
      if (m.is_discarded()) throw UserError(fmt::format("{}: an unreadable DevTools message", program_));
      return m;
    }
    const auto left = std::chrono::duration_cast<milliseconds>(until - std::chrono::steady_clock::now());
    if (left.count() <= 0) throw UserError(fmt::format("{} did not answer within {} s", program_, timeout.count() / 1000));
    pollfd p{from_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    char buf[65536];
    const ssize_t n = ::read(from_, buf, sizeof buf);
    if (n <= 0) throw UserError(fmt::format("{} ended unexpectedly (is it Chromium?)", program_));
    pending_.append(buf, static_cast<size_t>(n));
  }
}

json HeadlessBrowser::call(const std::string& method, json params, bool in_page) {
  const int id = next_id_++;
  json msg = {{"id", id}, {"method", method}, {"params", std::move(params)}};
  if (in_page) msg["sessionId"] = session_;
  std::string text = msg.dump();
  text.push_back('\0');
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(to_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw UserError(fmt::format("{} ended unexpectedly (is it Chromium?)", program_));
    done += static_cast<size_t>(n);
  }
  while (true) {
    json m = next_message(kAnswerTimeout);
    if (m.value("method", "") == "Page.loadEventFired") loaded_ = true;
    if (!m.contains("id") || m["id"] != id) continue;  // an event, or an answer to something else
    if (m.contains("error")) {
      throw UserError(fmt::format("{}: {} failed: {}", program_, method, m["error"].value("message", "?")));
    }
    return m.value("result", json::object());
  }
}

json HeadlessBrowser::evaluate(const std::string& expression) {
  const json r = call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
  if (r.contains("exceptionDetails")) {
    throw UserError(fmt::format("the page failed at '{}': {}", expression,
                                r["exceptionDetails"].value("text", "an exception")));
  }
  return r.contains("result") ? r["result"].value("value", json()) : json();
}

void HeadlessBrowser::open_viewer(const std::string& url) {
  loaded_ = false;
  call("Page.navigate", {{"url", url}});
  const auto until = std::chrono::steady_clock::now() + kAnswerTimeout;
  while (!loaded_) {
    if (next_message(kAnswerTimeout).value("method", "") == "Page.loadEventFired") loaded_ = true;
  }
  while (true) {
    const json s = evaluate(
        "(() => { const v = window.coadmViewer; return v ? {ready: !!v.ready, error: v.error || null} : null; })()");
    if (s.is_object() && s.value("ready", false)) return;
    if (s.is_object() && s.contains("error") && s["error"].is_string()) {
      throw UserError("the viewer could not show the trajectories: " + s["error"].get<std::string>());
    }
    if (std::chrono::steady_clock::now() > until) throw UserError(fmt::format("{}: the viewer did not start", program_));
    std::this_thread::sleep_for(milliseconds(50));
  }
}

std::string HeadlessBrowser::screenshot_png() {
  const json r = call("Page.captureScreenshot", {{"format", "png"}});
  return unbase64(r.value("data", ""));
}

}  // namespace coadm::view
