// Child processes and stop signals: the one way this project starts another
// program (never through a shell: every argument reaches the child as it is,
// so a path holding a quote or a semicolon is a path) and the one way a job
// learns that the user asked it to stop.
//
//   spawn_child    start a program from an argument vector (fork + exec; an
//                  exec failure is reported to the parent as a UserError)
//   poll_child     reap it if it ended, without waiting
//   wait_child     wait for it, up to a limit
//   stop_child     a signal, a grace period, then SIGKILL
//   run_plot_script  /usr/bin/python3 scripts/NAME ARGS..., output discarded
//   StopSignals    SIGINT and SIGTERM set a flag the job polls; a second one
//                  ends the process at once (the signal's default action)
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace coadm {

struct ChildOptions {
  std::string output;            // stdout and stderr appended to this file; empty: this process's
  bool own_group = false;        // its own process group: the terminal's Ctrl-C reaches the parent only
  bool die_with_parent = false;  // SIGTERM to the child when the parent dies
  bool search_path = false;      // argv[0] looked up in PATH (else a path)
};

// How a child ended.
struct ExitStatus {
  bool exited = false;  // exited (code) rather than killed (signal)
  int code = 0, signal = 0;
  bool ok() const { return exited && code == 0; }
  std::string describe() const;  // "exited with code 2", "killed by signal 9" (signal 0: unknown)
  static ExitStatus from_wait(int raw);
};

// Starts argv[0] with argv; throws UserError naming the program when it
// cannot be started (not found, not executable, no process).
pid_t spawn_child(const std::vector<std::string>& argv, const ChildOptions& options = {});
// The child's status if it has ended (reaped), else nothing.
std::optional<ExitStatus> poll_child(pid_t pid);
// Waits up to `limit` for the child; its status if it ended.
std::optional<ExitStatus> wait_child(pid_t pid, std::chrono::milliseconds limit);
// Sends `sig`, waits `grace`, then SIGKILL; the status it ended with.
ExitStatus stop_child(pid_t pid, int sig, std::chrono::milliseconds grace);
// Runs a program to its end (output as options say).
ExitStatus run_child(const std::vector<std::string>& argv, const ChildOptions& options = {});

// Runs the project's plot script scripts/NAME with ARGS under
// /usr/bin/python3, its output discarded; false (with a warning that names
// the script and what is needed) when it fails.
bool run_plot_script(const std::string& name, const std::vector<std::string>& args);

// While one lives, SIGINT and SIGTERM set its flag (and the signal's number)
// instead of ending the process, and restore the default action for both,
// so a second stop request ends the process at once. The destructor restores
// the default actions. One at a time.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  const std::atomic<bool>* flag() const;
  bool requested() const { return flag()->load(); }
  int signal() const;  // the signal that asked (0: none yet)
};

}  // namespace coadm
