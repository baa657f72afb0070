// Chromium, headless, driven over the DevTools protocol on a pipe
// (--remote-debugging-pipe: JSON messages ended by a NUL byte on file
// descriptors 3 and 4): one browser renders every frame of `coadm view
// --frames` (a launch per frame costs seconds). No network port is opened.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace coadm::view {

class HeadlessBrowser {
 public:
  // Starts `program` with a private profile in `profile` (removed at the end)
  // and a page of width x height CSS pixels. Throws UserError naming the
  // program when it cannot start or does not answer.
  HeadlessBrowser(const std::string& program, int width, int height, const std::filesystem::path& profile);
  ~HeadlessBrowser();
  HeadlessBrowser(const HeadlessBrowser&) = delete;
  HeadlessBrowser& operator=(const HeadlessBrowser&) = delete;

  // Loads url and waits for the viewer (window.coadmViewer) to be ready;
  // throws UserError with the page's own message when it reports an error.
  void open_viewer(const std::string& url);
  // Evaluates a JavaScript expression in the page; its value (JSON).
  nlohmann::json evaluate(const std::string& expression);
  // The page as PNG bytes.
  std::string screenshot_png();

 private:
  nlohmann::json call(const std::string& method, nlohmann::json params, bool in_page = true);
  nlohmann::json next_message(std::chrono::milliseconds timeout);
  std::string program_;
  std::filesystem::path profile_;
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  int next_id_ = 1;
  std::string session_, pending_;
  bool loaded_ = false;
};

}  // namespace coadm::view
