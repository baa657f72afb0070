// Faults of a whole distributed run: `coadm launch` (a private redis-server,
// one cloud, two edges, on 127.0.0.1) with its children killed by SIGKILL
// mid-run. The supervisor starts each again; the test checks what the issue
// asks of each fault:
//   an edge:  the cloud keeps training meanwhile; the restarted edge rejoins
//             (its messages reach the cloud again);
//   the cloud (COADM_FAULT_CYCLES times, 3 by default; scripts/soak.sh runs
//             20): the checkpoint on disk loads after every kill, the edges
//             are never restarted (they carry on by themselves), and the
//             resumed cloud continues from its checkpoint's counters;
//   redis-server: the edges and the cloud reconnect and training goes on.
// Then Ctrl-C (SIGINT) stops everything cleanly. Every wait is bounded.
#include <fmt/format.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "core/files.hpp"
#include "rl/actor_model.hpp"
#include "rl/bundle.hpp"

namespace coadm {

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

bool eventually(const std::function<bool()>& ok, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (ok()) return true;
    std::this_thread::sleep_for(100ms);
  }
  return ok();
}

nlohmann::json read_json(const fs::path& p) {
  try {
    return nlohmann::json::parse(read_file(p));
  } catch (...) {
    return nlohmann::json();
  }
}

// The last complete row of a CSV as named columns (empty when none).
std::map<std::string, std::string> last_row(const fs::path& p, const std::string& edge = "") {
  std::ifstream f(p);
  std::string header, line, last;
  std::getline(f, header);
  while (std::getline(f, line)) {
    if (edge.empty() || line.find("," + edge + ",") != std::string::npos) last = line;
  }
  std::map<std::string, std::string> row;
  std::stringstream h(header), v(last);
  std::string name, value;
  while (std::getline(h, name, ',') && std::getline(v, value, ',')) row[name] = value;
  return row;
}

int64_t column(const std::map<std::string, std::string>& row, const std::string& key) {
  const auto it = row.find(key);
  return it == row.end() || it->second.empty() ? -1 : static_cast<int64_t>(std::stod(it->second));
}

// The checkpoint's world-decision count; throws when the file is corrupt.
int64_t checkpoint_steps(const fs::path& p) {
  const rl::Bundle b = rl::Bundle::read(p, "checkpoint");
  return nlohmann::json::parse(b.at("meta", p.string())).at("counters").at("env_steps").get<int64_t>();
}

bool alive(pid_t pid) { return pid > 0 && ::kill(pid, 0) == 0; }

// Kills pid only while it is still one of the run's programs (a reaped
// child's pid may belong to another process by now).
void kill_if_ours(pid_t pid) {
  if (pid <= 0) return;
  std::ifstream f(fmt::format("/proc/{}/cmdline", pid));
  std::string cmd((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (cmd.find("coadm") != std::string::npos || cmd.find("redis-server") != std::string::npos) ::kill(pid, SIGKILL);
}

class Launch {
 public:
  explicit Launch(const fs::path& out) : out_(out) {
    fs::remove_all(out_);
    fs::create_directories(out_);
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string log = (out_.parent_path() / (out_.filename().string() + ".log")).string();
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      const std::string bin = std::string(COADM_BINARY_DIR) + "/src/cli/coadm";
      const std::string cfg = std::string(COADM_SOURCE_DIR) + "/tests/data/dist/tiny_dist.yaml";
      ::execl(bin.c_str(), bin.c_str(), "launch", "--edges", "2", "--worlds", "2", "--out", out_.c_str(),
              "--config", cfg.c_str(), "--minutes", "20", "--no-plots", "--quiet", static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Launch() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    // Children die with launch (PR_SET_PDEATHSIG); make sure of it.
    const nlohmann::json j = state();
    for (const char* k : {"cloud", "redis"}) {
      if (j.contains(k) && j[k].is_number()) kill_if_ours(j[k].get<pid_t>());
    }
    if (j.contains("edges")) {
      for (const auto& e : j["edges"]) kill_if_ours(e.get<pid_t>());
    }
  }
  nlohmann::json state() const { return read_json(out_ / "launch.json"); }
  pid_t child(const std::string& key, int index = -1) const {
    const nlohmann::json j = state();
    if (index >= 0) return j.contains(key) ? j[key][static_cast<size_t>(index)].get<pid_t>() : -1;
    return j.contains(key) ? j[key].get<pid_t>() : -1;
  }
  int64_t steps() const { return column(last_row(out_ / "train_log.csv"), "env_steps"); }
  int64_t updates() const { return column(last_row(out_ / "train_log.csv"), "updates"); }
  int64_t edge_messages(const std::string& id) const {
    return column(last_row(out_ / "edges.csv", id), "messages");
  }
  // Waits for a restarted child: a new pid in launch.json.
  bool restarted(const std::string& key, pid_t old, int index = -1) const {
    return eventually([&] { const pid_t p = child(key, index); return p > 0 && p != old && alive(p); }, 60s);
  }
  // SIGINT, then the exit code (-1: it did not end in time).
  int interrupt() {
    ::kill(pid_, SIGINT);
    int st = 0;
    const bool ended = eventually([&] { return ::waitpid(pid_, &st, WNOHANG) == pid_; }, 120s);
    if (!ended) return -1;
    pid_ = -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }

 private:
  fs::path out_;
  pid_t pid_ = -1;
};

int fault_cycles() {
  const char* env = std::getenv("COADM_FAULT_CYCLES");
  return env ? std::max(1, std::atoi(env)) : 3;
}

}  // namespace

TEST(LaunchFaults, KilledEdgesCloudAndBrokerRecover) {
  const fs::path out = fs::temp_directory_path() / fmt::format("coadm-launch-faults-{}", ::getpid());
  Launch launch(out);
  ASSERT_TRUE(eventually([&] { return launch.updates() > 0 && launch.edge_messages("edge-2") > 0; }, 120s))
      << "the run did not start training; see " << out.string() << ".log";

  // --- an edge
  const pid_t edge1 = launch.child("edges", 0), edge2 = launch.child("edges", 1);
  ASSERT_TRUE(alive(edge1));
  ::kill(edge1, SIGKILL);
  const int64_t updates_at_kill = launch.updates();
  ASSERT_TRUE(launch.restarted("edges", edge1, 0));
  EXPECT_TRUE(eventually([&] { return launch.updates() > updates_at_kill; }, 30s)) << "the cloud stopped training";
  const int64_t msgs = launch.edge_messages("edge-1");
  // More than the killed edge could have left unread (its backlog limit, 4).
  EXPECT_TRUE(eventually([&] { return launch.edge_messages("edge-1") > msgs + 10; }, 60s))
      << "the restarted edge did not rejoin";
  EXPECT_EQ(launch.child("edges", 1), edge2);

  // --- the cloud, at random moments
  std::mt19937 rng(static_cast<unsigned>(::getpid()));
  const int cycles = fault_cycles();
  for (int k = 0; k < cycles; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(300, 3000)(rng)));
    const pid_t cloud = launch.child("cloud");
    ASSERT_TRUE(alive(cloud));
    const int64_t logged = launch.steps();
    ::kill(cloud, SIGKILL);
    int64_t ckpt = -1;
    ASSERT_NO_THROW(ckpt = checkpoint_steps(out / "checkpoint.bin")) << "cycle " << k << ": corrupt checkpoint";
    ASSERT_TRUE(launch.restarted("cloud", cloud)) << "cycle " << k;
    // Resumed from the checkpoint (its log cut back to it): the log goes on
    // past what the killed cloud had logged and checkpointed.
    const int64_t mark = std::max(logged, ckpt);
    EXPECT_TRUE(eventually([&] { return launch.steps() > mark; }, 90s)) << "cycle " << k << ": no progress after resume";
    const pid_t e1 = launch.child("edges", 0), e2 = launch.child("edges", 1);
    EXPECT_TRUE(alive(e1) && alive(e2)) << "cycle " << k << ": the edges did not carry on";
  }
  const nlohmann::json st = launch.state();
  EXPECT_EQ(st["restarts"]["cloud"].get<int>(), cycles);
  EXPECT_EQ(st["restarts"]["edge-2"].get<int>(), 0);

  // --- the broker
  const pid_t redis = launch.child("redis");
  ::kill(redis, SIGKILL);
  const int64_t steps_at_kill = launch.steps();
  ASSERT_TRUE(launch.restarted("redis", redis));
  const int64_t m1 = launch.edge_messages("edge-1"), m2 = launch.edge_messages("edge-2");
  EXPECT_TRUE(eventually([&] {
    return launch.steps() > steps_at_kill && launch.edge_messages("edge-1") > m1 && launch.edge_messages("edge-2") > m2;
  }, 90s)) << "edges and cloud did not reconnect";

  // --- Ctrl-C
  const pid_t cloud = launch.child("cloud");
  const pid_t e1 = launch.child("edges", 0), e2 = launch.child("edges", 1), r = launch.child("redis");
  EXPECT_EQ(launch.interrupt(), 0);
  EXPECT_FALSE(alive(cloud));
  EXPECT_FALSE(alive(e1));
  EXPECT_FALSE(alive(e2));
  EXPECT_FALSE(alive(r));
  EXPECT_NO_THROW(checkpoint_steps(out / "checkpoint.bin"));
  EXPECT_NO_THROW(rl::ActorModel::load(out / "actor.pt"));
  EXPECT_FALSE(fs::exists(st["tmp"].get<std::string>())) << "the private broker directory was left behind";
  fs::remove_all(out);
}

}  // namespace coadm
