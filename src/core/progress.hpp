// A one-line progress display for long work: "label  done/total  rate/s  ETA".
// Redraws in place on a terminal (at most every 0.25 s), prints a plain line
// every few seconds otherwise, so logs stay readable. out = nullptr: silent.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace coadm {

class Progress {
 public:
  Progress(std::string label, uint64_t total, std::string unit = "it", std::FILE* out = stderr);
  ~Progress();

  // Sets the number of completed items; extra is appended to the line.
  void update(uint64_t done, const std::string& extra = "");
  // Prints the final line with the total time (since construction).
  void finish(const std::string& extra = "");
  // The next stage of the same work on the same line: new label, total and
  // unit, its rate and ETA counted from now (the final line's time stays
  // the whole work's).
  void restart(std::string label, uint64_t total, std::string unit);

  double elapsed_s() const;
  static std::string format_duration(double seconds);

 private:
  void draw(bool final_line, const std::string& extra);

  std::string label_, unit_;
  uint64_t total_, done_ = 0;
  std::FILE* out_;
  bool tty_, finished_ = false;
  std::chrono::steady_clock::time_point start_, stage_start_, last_draw_;
};

}  // namespace coadm
