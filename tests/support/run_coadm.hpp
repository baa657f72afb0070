// Runs the built coadm binary with arguments (a shell command line) and
// returns its exit code and everything it printed (stdout and stderr).
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace coadm::testing {

struct CommandResult {
  int code;  // exit code; -1 when it did not exit normally
  std::string output;
};

inline CommandResult run_coadm(const std::string& args) {
  const std::string cmd = std::string(COADM_BINARY_DIR) + "/src/cli/coadm " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace coadm::testing
