// A Redis connection for the distributed roles (Debian's libhiredis 0.14,
// synchronous API): the broker's address, its credentials, binary-safe
// commands and reconnection with backoff. hiredis stays in redis.cpp.
//
// Address: redis://[USER@]HOST:PORT (USER: a Redis ACL user; none: the
// default user). The password is never part of the URL: it comes from a file
// readable by its owner only (0600, read_password_file). A broker that is not
// on the loopback interface is refused without a password (hiredis 0.14 has
// no TLS: put such a link in a tunnel, README "Several hosts").
#pragma once

#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"

struct redisContext;
struct redisReply;

namespace coadm::edgecloud {

struct BrokerAddress {
  std::string host = "127.0.0.1";
  int port = 6379;
  std::string user;      // empty: the default user
  std::string password;  // empty: none
  bool loopback() const;  // 127.0.0.0/8, ::1 or localhost
  std::string url() const;  // redis://[USER@]HOST:PORT (no password)
  // Throws UserError naming the URL and what is wrong with it.
  static BrokerAddress parse(const std::string& url);
};

// The password in `path` (its first line). Throws UserError when the file is
// missing, empty, or readable or writable by group or others.
std::string read_password_file(const std::string& path);
// Throws UserError for a non-loopback broker without a password.
void check_broker_security(const BrokerAddress& a);

// Connection or I/O failure (the broker is away): retry later.
class BrokerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// The broker refused the credentials or the command (WRONGPASS, NOAUTH,
// NOPERM): retrying cannot help.
class BrokerAuthError : public UserError {
 public:
  using UserError::UserError;
};

// One node of a reply (the root owns the tree).
class Reply {
 public:
  Reply() = default;
  bool is_nil() const;
  bool is_error() const;
  bool is_array() const;
  bool is_string() const;  // bulk string or status
  bool is_integer() const;
  std::string_view str() const;  // string, status or error text
  long long integer() const;
  size_t size() const;          // array elements
  Reply at(size_t i) const;     // array element

 private:
  friend class Redis;
  Reply(std::shared_ptr<redisReply> root, const redisReply* node) : root_(std::move(root)), node_(node) {}
  std::shared_ptr<redisReply> root_;
  const redisReply* node_ = nullptr;
};

// Reconnection delays: 100 ms doubling to max_ms, reset on success.
class Backoff {
 public:
  explicit Backoff(int max_ms = 5000) : max_ms_(max_ms) {}
  bool ready() const { return std::chrono::steady_clock::now() >= next_; }
  void failed();
  void succeeded() { delay_ms_ = 100; next_ = {}; }
  int delay_ms() const { return delay_ms_; }

 private:
  int max_ms_, delay_ms_ = 100;
  std::chrono::steady_clock::time_point next_{};
};

// The broker settings of the roles (coadm launch writes them; README
// "Several hosts" shows them):
// ACL lines of the two users. Edges may append experience, read the spec,
// the actor and the cloud's read position, and write their status; the
// cloud reads, acknowledges and resets experience and writes the spec and
// the actor; neither may run administrative commands; the default user is off.
std::string acl_rules(const std::string& cloud_password, const std::string& edge_password);
// redis.conf lines of coadm launch's persistence: none. The stream is
// transient (bounded, trimmed), and after a broker restart the cloud writes
// the spec and its newest actor again (CloudLink); AOF (appendonly yes,
// appendfsync everysec) keeps the pending entries across a broker crash at a
// cost measured in bench/README.md.
extern const char* const kLaunchPersistence;
// redis.conf lines that bound what any client (an edge with a valid password
// included) can make the broker hold: no single argument above 72 MB (an
// experience message is at most 64 MiB; the cloud refuses anything larger,
// and the broker now never stores it), a query buffer of at most 128 MB per
// client, and 4 GB of data in all, past which writes fail (noeviction: the
// broker refuses new entries rather than dropping the cloud's). An edge whose
// XADD fails this way treats the broker as away: it collects on, holds at
// most its --buffer of messages (dropping and counting the oldest) and retries.
extern const char* const kBrokerLimits;

class Redis {
 public:
  explicit Redis(BrokerAddress address, std::chrono::milliseconds timeout = std::chrono::milliseconds(2000));
  ~Redis();
  Redis(const Redis&) = delete;
  Redis& operator=(const Redis&) = delete;

  // Connects and authenticates when not connected. Throws BrokerError when
  // the broker cannot be reached, BrokerAuthError when it refuses the credentials.
  void connect();
  bool connected() const { return ctx_ != nullptr; }
  void disconnect();
  const BrokerAddress& address() const { return address_; }
  // Socket timeout of the next commands (a blocking read must exceed its BLOCK time).
  void set_timeout(std::chrono::milliseconds t);

  // Runs one command with binary-safe arguments (connecting first when
  // needed). An I/O failure disconnects and throws BrokerError; a refusal of
  // the credentials or permissions throws BrokerAuthError; other error
  // replies are returned (Reply::is_error).
  Reply command(const std::vector<std::string_view>& args);
  Reply command(std::initializer_list<std::string_view> args) {
    return command(std::vector<std::string_view>(args));
  }
  // command(), throwing BrokerError on an error reply too.
  Reply checked(const std::vector<std::string_view>& args);
  Reply checked(std::initializer_list<std::string_view> args) {
    return checked(std::vector<std::string_view>(args));
  }

 private:
  BrokerAddress address_;
  std::chrono::milliseconds timeout_;
  redisContext* ctx_ = nullptr;
};

}  // namespace coadm::edgecloud
