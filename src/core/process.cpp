#include "core/process.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include "core/error.hpp"

namespace coadm {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::string ExitStatus::describe() const {
  if (exited) return fmt::format("exited with code {}", code);
  if (signal == 0) return "ended, its status unknown (reaped elsewhere)";
  return fmt::format("killed by signal {}", signal);
}

ExitStatus ExitStatus::from_wait(int raw) {
  ExitStatus s;
  if (WIFEXITED(raw)) {
    s.exited = true;
    s.code = WEXITSTATUS(raw);
  } else if (WIFSIGNALED(raw)) {
    s.signal = WTERMSIG(raw);
  }
  return s;
}

pid_t spawn_child(const std::vector<std::string>& args, const ChildOptions& o) {
  if (args.empty() || args[0].empty()) throw UserError("spawn_child: no program to start");
  // Everything the child needs is built before fork: between fork and exec
  // it calls only async-signal-safe functions.
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int fd_out = -1;
  if (!o.output.empty()) {
    fd_out = ::open(o.output.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd_out < 0) throw UserError(fmt::format("cannot open {} for {}'s output: {}", o.output, args[0],
                                                std::strerror(errno)));
  }
  // The exec's errno comes back through a pipe that closes on a successful exec.
  int report[2];
  if (::pipe2(report, O_CLOEXEC) != 0) {
    if (fd_out >= 0) ::close(fd_out);
    throw UserError(fmt::format("cannot start {}: {}", args[0], std::strerror(errno)));
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (o.own_group) ::setpgid(0, 0);
    if (o.die_with_parent) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
    }
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    if (fd_out >= 0) {
      ::dup2(fd_out, 1);
      ::dup2(fd_out, 2);
    }
    if (o.search_path) {
      ::execvp(argv[0], argv.data());
    } else {
      ::execv(argv[0], argv.data());
    }
    const int e = errno;
    [[maybe_unused]] const ssize_t w = ::write(report[1], &e, sizeof(e));
    ::_exit(127);
  }
  const int fork_errno = errno;
  ::close(report[1]);
  if (fd_out >= 0) ::close(fd_out);
  if (pid < 0) {
    ::close(report[0]);
    throw UserError(fmt::format("cannot start {}: {}", args[0], std::strerror(fork_errno)));
  }
  int child_errno = 0;
  ssize_t n;
  do {
    n = ::read(report[0], &child_errno, sizeof(child_errno));
  } while (n < 0 && errno == EINTR);
  ::close(report[0]);
  if (n == static_cast<ssize_t>(sizeof(child_errno))) {
    int st = 0;
    ::waitpid(pid, &st, 0);
    throw UserError(fmt::format("cannot start {}: {}", args[0], std::strerror(child_errno)));
  }
  return pid;
}

std::optional<ExitStatus> poll_child(pid_t pid) {
  int st = 0;
  const pid_t r = ::waitpid(pid, &st, WNOHANG);
  if (r == pid) return ExitStatus::from_wait(st);
  if (r < 0 && errno == ECHILD) return ExitStatus{};  // reaped elsewhere or not ours: gone
  return std::nullopt;
}

std::optional<ExitStatus> wait_child(pid_t pid, milliseconds limit) {
  const auto until = Clock::now() + limit;
  while (true) {
    if (auto s = poll_child(pid)) return s;
    if (Clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(milliseconds(20));
  }
}

ExitStatus stop_child(pid_t pid, int sig, milliseconds grace) {
  ::kill(pid, sig);
  if (auto s = wait_child(pid, grace)) return *s;
  ::kill(pid, SIGKILL);
  if (auto s = wait_child(pid, milliseconds(10000))) return *s;
  return ExitStatus{};
}

ExitStatus run_child(const std::vector<std::string>& argv, const ChildOptions& options) {
  const pid_t pid = spawn_child(argv, options);
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0) {
    if (errno != EINTR) return ExitStatus{};
  }
  return ExitStatus::from_wait(st);
}

bool run_plot_script(const std::string& name, const std::vector<std::string>& args) {
  const std::string python = "/usr/bin/python3";
  std::vector<std::string> argv = {python, std::string(COADM_SCRIPTS_DIR) + "/" + name};
  argv.insert(argv.end(), args.begin(), args.end());
  ChildOptions o;
  o.output = "/dev/null";
  std::string why;
  try {
    const ExitStatus s = run_child(argv, o);
    if (s.ok()) return true;
    why = s.describe();
  } catch (const UserError& e) {
    why = e.what();
  }
  std::fprintf(stderr, "warning: plots skipped: %s %s %s (it needs /usr/bin/python3 with matplotlib: "
               "scripts/setup.sh)\n", python.c_str(), name.c_str(), why.c_str());
  return false;
}

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_stop_signal{0};
std::atomic<bool> g_installed{false};

extern "C" void on_stop_signal(int sig) {
  g_stop_signal.store(sig);
  g_stop.store(true);
  // A second request, of either kind, ends the process at once.
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

}  // namespace

StopSignals::StopSignals() {
  COADM_CHECK(!g_installed.exchange(true), "StopSignals: one at a time");
  g_stop = false;
  g_stop_signal = 0;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

StopSignals::~StopSignals() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  g_installed = false;
}

const std::atomic<bool>* StopSignals::flag() const { return &g_stop; }
int StopSignals::signal() const { return g_stop_signal.load(); }

}  // namespace coadm
