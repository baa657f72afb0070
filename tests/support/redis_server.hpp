// A private redis-server for tests: 127.0.0.1, a free port, a temporary
// directory, ACL users of the roles (the same rights `coadm launch` gives)
// plus "admin" (everything, for tests that write raw messages), the default
// user off. Persistence: kAlways (AOF, fsync on every write: a kill9 loses
// nothing, for crash tests), kEverySec (AOF, fsync every second), kLaunch
// (what `coadm launch` configures: none).
// stop() (and the destructor) kills it and removes the
// directory; kill9() and restart() simulate a crash and its recovery on the
// same port and data.
#pragma once

#include <fcntl.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "edgecloud/redis.hpp"

namespace coadm::testing {

class RedisServer {
 public:
  enum class Persistence { kAlways, kEverySec, kLaunch };
  explicit RedisServer(Persistence persistence = Persistence::kAlways) {
    char tmpl[] = "/tmp/coadm-redis-test-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error("mkdtemp");
    dir_ = tmpl;
    port_ = free_port();
    write(dir_ / "users.acl", "user admin on >admin-pw ~* &* +@all\n" + edgecloud::acl_rules("cloud-pw", "edge-pw"));
    write(dir_ / "redis.conf",
          fmt::format("bind 127.0.0.1\nport {}\ndaemonize no\ndir {}\naclfile {}/users.acl\n{}{}save \"\"\n"
                      "logfile {}/redis.log\n",
                      port_, dir_.string(), dir_.string(), edgecloud::kBrokerLimits,
                      persistence == Persistence::kAlways     ? std::string("appendonly yes\nappendfsync always\n")
                      : persistence == Persistence::kEverySec ? std::string("appendonly yes\nappendfsync everysec\n")
                                                              : std::string(edgecloud::kLaunchPersistence),
                      dir_.string()));
    start();
  }
  ~RedisServer() {
    stop();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  RedisServer(const RedisServer&) = delete;
  RedisServer& operator=(const RedisServer&) = delete;

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  edgecloud::BrokerAddress address(const std::string& user, const std::string& password) const {
    edgecloud::BrokerAddress a;
    a.host = "127.0.0.1";
    a.port = port_;
    a.user = user;
    a.password = password;
    return a;
  }
  edgecloud::BrokerAddress admin() const { return address("admin", "admin-pw"); }
  edgecloud::BrokerAddress cloud() const { return address("coadm-cloud", "cloud-pw"); }
  edgecloud::BrokerAddress edge() const { return address("coadm-edge", "edge-pw"); }

  void start() {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, 1);
      ::dup2(null, 2);
      const std::string conf = (dir_ / "redis.conf").string();
      ::execlp("redis-server", "redis-server", conf.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    edgecloud::Redis probe(admin(), std::chrono::milliseconds(300));
    for (int i = 0; i < 100; ++i) {
      try {
        if (probe.checked({"PING"}).str() == "PONG") return;
      } catch (const edgecloud::BrokerError&) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    throw std::runtime_error("redis-server did not start (is it installed? scripts/setup.sh)");
  }
  void kill9() { signal_and_wait(SIGKILL); }
  void stop() { signal_and_wait(SIGTERM); }
  void restart() {
    kill9();
    start();
  }

 private:
  void signal_and_wait(int sig) {
    if (pid_ <= 0) return;
    ::kill(pid_, sig);
    int st = 0;
    ::waitpid(pid_, &st, 0);
    pid_ = -1;
  }
  static void write(const std::filesystem::path& p, const std::string& text) {
    std::ofstream(p) << text;
    std::filesystem::permissions(p, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  }
  static int free_port() {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof(a);
    ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof(a));
    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
    const int port = ntohs(a.sin_port);
    ::close(s);
    return port;
  }

  std::filesystem::path dir_;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace coadm::testing
