// Error tiers (see STYLE.md):
//  - COADM_ASSERT: programmer errors, debug builds only.
//  - COADM_CHECK: internal invariants, always on, throws InternalError.
//  - UserError (and ConfigError): bad user input, caught by the CLI, exit code 2.
//  - Interrupted: a job stopped by Ctrl-C with its state saved, exit code 130.
#pragma once

#include <cassert>
#include <stdexcept>
#include <string>

namespace coadm {

// Bad input from the user: config, files, command line, network messages.
class UserError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A config value that is missing, of the wrong type or out of range. The
// message always names the file, the key path and the offending value.
class ConfigError : public UserError {
 public:
  ConfigError(const std::string& file, const std::string& key, const std::string& value,
              const std::string& why)
      : UserError(file + ": key '" + key + "'" + (value.empty() ? "" : " = '" + value + "'") +
                  ": " + why),
        file_(file),
        key_(key),
        value_(value) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }

 private:
  std::string file_, key_, value_;
};

// A job stopped by the user (Ctrl-C) before it finished, its state saved:
// the CLI prints the message and exits with 130 (the shell's code for
// SIGINT), so a script or an experiment never takes it for a finished job.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A broken internal invariant: a bug, not bad input.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

}  // namespace coadm

#define COADM_ASSERT(cond) assert(cond)
#define COADM_CHECK(cond, msg)                                                             \
  do {                                                                                     \
    if (!(cond))                                                                           \
      throw ::coadm::InternalError(std::string(__FILE__) + ":" + std::to_string(__LINE__) + \
                                   ": check failed: " #cond ": " + (msg));                \
  } while (0)
