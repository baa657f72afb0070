#include "edgecloud/launch.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.hpp"
#include "core/files.hpp"
#include "core/process.hpp"
#include "edgecloud/redis.hpp"
#include "edgecloud/redis_transport.hpp"

namespace coadm::edgecloud {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace {

int free_loopback_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  if (s < 0) throw UserError("launch: cannot open a socket to find a free port");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof(a);
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0 ||
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(s);
    throw UserError("launch: no free port on 127.0.0.1");
  }
  const int port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

std::string random_password() {
  std::ifstream f("/dev/urandom", std::ios::binary);
  unsigned char b[24];
  if (!f.read(reinterpret_cast<char*>(b), sizeof(b))) throw UserError("launch: cannot read /dev/urandom");
  std::string s;
  for (unsigned char c : b) s += fmt::format("{:02x}", c);
  return s;
}

// A file only its owner may read (created with mode 0600 before anything is written).
void write_private(const fs::path& p, const std::string& text) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) throw UserError(fmt::format("launch: cannot write {}", p.string()));
  const ssize_t n = ::write(fd, text.data(), text.size());
  ::close(fd);
  if (n != static_cast<ssize_t>(text.size())) throw UserError(fmt::format("launch: cannot write {}", p.string()));
}

struct Child {
  std::string name;
  std::vector<std::string> argv;
  std::string log;  // empty: this process's stdout/stderr
  pid_t pid = -1;
  int restarts = 0;
  bool done = false;  // exited and not to be restarted
  Clock::time_point restart_at{};
};

// Each child in its own process group (the terminal's Ctrl-C reaches launch
// only, which stops them in order) and ending with launch.
pid_t spawn(const Child& c) {
  ChildOptions o;
  o.output = c.log;
  o.own_group = true;
  o.die_with_parent = true;
  o.search_path = true;
  return spawn_child(c.argv, o);
}

void stop_child(Child& c, int sig, milliseconds grace) {
  if (c.pid <= 0) return;
  coadm::stop_child(c.pid, sig, grace);
  c.pid = -1;
}

}  // namespace

void launch(const LaunchPlan& plan) {
  const std::vector<std::string>& extras = plan.cloud_args;
  for (const std::string& e : extras) {
    for (const std::string own : {"--broker", "--password-file", "--run", "--worlds"}) {
      if (e == own || e.starts_with(own + "=")) throw UserError(fmt::format("launch: {} is launch's to set", own));
    }
  }
  fs::path out = fs::absolute(plan.out).lexically_normal();
  if (out.filename().empty()) out = out.parent_path();  // a trailing separator
  std::string run = plan.run.empty() ? out.filename().string() : plan.run;
  RunKeys::of(run);  // a valid run name before anything starts
  ensure_directory(out);

  char tmpl[] = "/tmp/coadm-launch-XXXXXX";
  if (!::mkdtemp(tmpl)) throw UserError("launch: cannot create a temporary directory");
  const fs::path tmp = tmpl;  // mode 0700
  const int port = free_loopback_port();
  const std::string cloud_pw = random_password(), edge_pw = random_password();
  write_private(tmp / "cloud.pass", cloud_pw + "\n");
  write_private(tmp / "edge.pass", edge_pw + "\n");
  // The roles' rights (README "Several hosts"): edges append experience,
  // read the spec and the actor and write their status; the cloud reads,
  // acknowledges and resets experience and writes the spec and the actor.
  write_private(tmp / "users.acl", acl_rules(cloud_pw, edge_pw));
  write_private(tmp / "redis.conf",
                fmt::format("bind 127.0.0.1\nport {}\nprotected-mode yes\ndaemonize no\ndir {}\n"
                            "aclfile {}/users.acl\n{}{}save \"\"\nlogfile {}/redis.log\n",
                            port, tmp.string(), tmp.string(), kLaunchPersistence, kBrokerLimits, tmp.string()));
  const std::string self = plan.self.empty() ? fs::read_symlink("/proc/self/exe").string() : plan.self;
  const std::string cloud_url = fmt::format("redis://coadm-cloud@127.0.0.1:{}", port);
  const std::string edge_url = fmt::format("redis://coadm-edge@127.0.0.1:{}", port);

  Child redis{"redis-server", {plan.redis, (tmp / "redis.conf").string()}, "/dev/null"};
  Child cloud{"cloud", {self, "cloud", "--broker", cloud_url, "--password-file", (tmp / "cloud.pass").string(),
                        "--run", run, "--out", out.string()}, ""};
  cloud.argv.insert(cloud.argv.end(), extras.begin(), extras.end());
  std::vector<Child> edges;
  for (int k = 0; k < plan.edges; ++k) {
    const std::string id = fmt::format("edge-{}", k + 1);
    edges.push_back(Child{id,
                          {self, "edge", "--broker", edge_url, "--password-file", (tmp / "edge.pass").string(),
                           "--run", run, "--worlds", std::to_string(plan.worlds), "--threads",
                           std::to_string(plan.threads), "--id", id, "--quiet"},
                          (out / (id + ".log")).string()});
  }
  auto write_state = [&] {
    nlohmann::json j = {{"run", run}, {"port", port}, {"broker", cloud_url}, {"tmp", tmp.string()},
                        {"redis", redis.pid}, {"cloud", cloud.pid}, {"launch", ::getpid()},
                        {"restarts", {{"redis", redis.restarts}, {"cloud", cloud.restarts}}}};
    for (const Child& e : edges) {
      j["edges"].push_back(e.pid);
      j["restarts"][e.name] = e.restarts;
    }
    write_text_atomic(out / "launch.json", j.dump(2) + "\n");
  };
  // Ctrl-C or SIGTERM stops the run in order; a second one while stopping
  // ends launch at once (its children get SIGTERM as it dies).
  const StopSignals stop;
  auto cleanup = [&] {
    stop_child(cloud, SIGINT, milliseconds(120000));
    for (Child& e : edges) stop_child(e, SIGTERM, milliseconds(10000));
    stop_child(redis, SIGTERM, milliseconds(10000));
    std::error_code ec;
    fs::remove_all(tmp, ec);
  };

  int rc = 0;
  try {
    redis.pid = spawn(redis);
    // Wait for the broker (as the cloud user: the ACL file is in force).
    {
      BrokerAddress a = BrokerAddress::parse(cloud_url);
      a.password = cloud_pw;
      Redis probe(a, milliseconds(500));
      const auto until = Clock::now() + std::chrono::seconds(15);
      while (true) {
        try {
          if (probe.checked({"PING"}).str() == "PONG") break;
        } catch (const BrokerError&) {
        }
        if (const auto st = poll_child(redis.pid)) {
          redis.pid = -1;
          throw UserError(fmt::format("launch: {} {} at start (its log: {}/redis.log)", plan.redis, st->describe(),
                                      tmp.string()));
        }
        if (Clock::now() > until) throw UserError("launch: redis-server did not answer within 15 s");
        std::this_thread::sleep_for(milliseconds(100));
      }
    }
    fmt::print("launch: broker 127.0.0.1:{} (private, ACL users coadm-cloud and coadm-edge), run {}, {} edges x "
               "{} worlds -> {}\n",
               port, run, plan.edges, plan.worlds, out.string());
    std::fflush(stdout);
    cloud.pid = spawn(cloud);
    for (Child& e : edges) e.pid = spawn(e);
    write_state();

    bool finished = false;
    while (!stop.requested() && !finished) {
      std::this_thread::sleep_for(milliseconds(100));
      bool changed = false;
      auto reap = [&](Child& c) -> std::optional<ExitStatus> {
        if (c.pid <= 0) return std::nullopt;
        const auto st = poll_child(c.pid);
        if (!st) return std::nullopt;
        c.pid = -1;
        changed = true;
        return st;
      };
      auto restartable = [&](const ExitStatus& st) { return !st.exited && !plan.no_restart; };
      if (auto st = reap(redis)) {
        if (!restartable(*st)) throw UserError(fmt::format("launch: redis-server {}", st->describe()));
        fmt::print(stderr, "launch: redis-server {}; starting it again\n", st->describe());
        redis.restart_at = Clock::now() + milliseconds(500);
      }
      if (auto st = reap(cloud)) {
        if (!restartable(*st)) {
          rc = st->exited ? st->code : 1;
          if (rc != 0) fmt::print(stderr, "launch: the cloud {}\n", st->describe());
          finished = true;
          continue;
        }
        fmt::print(stderr, "launch: the cloud {}; starting it again with --resume\n", st->describe());
        cloud.restart_at = Clock::now() + milliseconds(500);
      }
      for (Child& e : edges) {
        if (auto st = reap(e)) {
          if (restartable(*st)) {
            fmt::print(stderr, "launch: {} {}; starting it again\n", e.name, st->describe());
            e.restart_at = Clock::now() + milliseconds(1000);
          } else {
            e.done = true;
            if (st->code != 0) {
              throw UserError(fmt::format("launch: {} {} (its log: {})", e.name, st->describe(), e.log));
            }
          }
        }
      }
      const auto now = Clock::now();
      if (redis.pid < 0 && now >= redis.restart_at) {
        redis.pid = spawn(redis);
        ++redis.restarts;
        changed = true;
      }
      if (cloud.pid < 0 && now >= cloud.restart_at) {
        Child again = cloud;
        if (fs::exists(out / "checkpoint.bin") &&
            std::find(again.argv.begin(), again.argv.end(), "--resume") == again.argv.end()) {
          again.argv.push_back("--resume");
        }
        cloud.pid = spawn(again);
        ++cloud.restarts;
        changed = true;
      }
      for (Child& e : edges) {
        if (!e.done && e.pid < 0 && now >= e.restart_at) {
          e.pid = spawn(e);
          ++e.restarts;
          changed = true;
        }
      }
      if (changed) write_state();
    }
    if (stop.requested()) fmt::print(stderr, "launch: stopping (cloud, then edges, then the broker)\n");
    // The cloud published its final actor: the edges stop by themselves.
    for (Child& e : edges) {
      if (e.pid > 0 && wait_child(e.pid, milliseconds(stop.requested() ? 0 : 10000))) e.pid = -1;
    }
    cleanup();
    write_state();
  } catch (...) {
    cleanup();
    throw;
  }
  if (rc != 0) throw UserError(fmt::format("launch: the cloud failed (exit code {})", rc));
  fmt::print("launch: done; logs in {}\n", out.string());
}

}  // namespace coadm::edgecloud
