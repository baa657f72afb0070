#include "edgecloud/redis.hpp"

#include <fmt/format.h>
#include <hiredis/hiredis.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <regex>

namespace coadm::edgecloud {

namespace {

timeval to_timeval(std::chrono::milliseconds t) {
  timeval tv;
  tv.tv_sec = static_cast<time_t>(t.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((t.count() % 1000) * 1000);
  return tv;
}

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

bool refusal(std::string_view err) {
  return starts_with(err, "WRONGPASS") || starts_with(err, "NOAUTH") || starts_with(err, "NOPERM") ||
         starts_with(err, "ERR invalid password") || starts_with(err, "ERR AUTH");
}

}  // namespace

std::string acl_rules(const std::string& cloud_password, const std::string& edge_password) {
  return fmt::format(
      "user default off\n"
      "user coadm-cloud on >{} ~coadm:* &coadm:* -@all +ping +info +multi +exec +discard +get +set +del "
      "+publish +xgroup +xreadgroup +xack +xlen +xinfo +xpending +hexists +hget +hgetall\n"
      "user coadm-edge on >{} %W~coadm:*:experience %R~coadm:*:spec %R~coadm:*:actor %R~coadm:*:actor:version "
      "%R~coadm:*:read ~coadm:*:edges -@all +ping +xadd +get +hset\n",
      cloud_password, edge_password);
}

const char* const kLaunchPersistence = "appendonly no\n";
const char* const kBrokerLimits =
    "proto-max-bulk-len 72mb\nclient-query-buffer-limit 128mb\nmaxmemory 4gb\nmaxmemory-policy noeviction\n";

bool BrokerAddress::loopback() const {
  if (host == "localhost") return true;
  in_addr v4;
  if (::inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;  // 127.0.0.0/8
  in6_addr v6;
  return ::inet_pton(AF_INET6, host.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

std::string BrokerAddress::url() const {
  return fmt::format("redis://{}{}:{}", user.empty() ? "" : user + "@", host, port);
}

BrokerAddress BrokerAddress::parse(const std::string& url) {
  static const std::regex re(R"(^redis://(?:([A-Za-z0-9_.\-]+)@)?([A-Za-z0-9_.\-]+|\[[0-9a-fA-F:]+\]):([0-9]{1,5})/?$)");
  std::smatch m;
  if (!std::regex_match(url, m, re)) {
    throw UserError(fmt::format("--broker {}: expected redis://[USER@]HOST:PORT (the password comes from "
                                "--password-file, never from the URL)", url));
  }
  BrokerAddress a;
  a.user = m[1].str();
  a.host = m[2].str();
  if (a.host.front() == '[') a.host = a.host.substr(1, a.host.size() - 2);
  a.port = std::stoi(m[3].str());
  if (a.port < 1 || a.port > 65535) throw UserError(fmt::format("--broker {}: port {} out of range", url, a.port));
  return a;
}

std::string read_password_file(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) throw UserError(fmt::format("--password-file {}: cannot read it", path));
  if ((st.st_mode & 077) != 0) {
    throw UserError(fmt::format("--password-file {}: permissions {:o} let others read it; chmod 600 {}", path,
                                st.st_mode & 0777, path));
  }
  std::ifstream f(path);
  std::string line;
  if (!f || !std::getline(f, line)) throw UserError(fmt::format("--password-file {}: cannot read it", path));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  if (line.empty()) throw UserError(fmt::format("--password-file {}: the first line is empty", path));
  return line;
}

void check_broker_security(const BrokerAddress& a) {
  if (!a.loopback() && a.password.empty()) {
    throw UserError(fmt::format("--broker {}: a broker on another host needs a user and a password "
                                "(--password-file) and a tunnel for the link (hiredis 0.14 has no TLS)",
                                a.url()));
  }
}

bool Reply::is_nil() const { return !node_ || node_->type == REDIS_REPLY_NIL; }
bool Reply::is_error() const { return node_ && node_->type == REDIS_REPLY_ERROR; }
bool Reply::is_array() const { return node_ && node_->type == REDIS_REPLY_ARRAY; }
bool Reply::is_string() const {
  return node_ && (node_->type == REDIS_REPLY_STRING || node_->type == REDIS_REPLY_STATUS);
}
bool Reply::is_integer() const { return node_ && node_->type == REDIS_REPLY_INTEGER; }
std::string_view Reply::str() const {
  if (!node_ || !node_->str) return {};
  return std::string_view(node_->str, node_->len);
}
long long Reply::integer() const { return node_ ? node_->integer : 0; }
size_t Reply::size() const { return is_array() ? node_->elements : 0; }
Reply Reply::at(size_t i) const {
  if (i >= size()) return Reply(root_, nullptr);
  return Reply(root_, node_->element[i]);
}

void Backoff::failed() {
  next_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(delay_ms_);
  delay_ms_ = std::min(max_ms_, delay_ms_ * 2);
}

Redis::Redis(BrokerAddress address, std::chrono::milliseconds timeout)
    : address_(std::move(address)), timeout_(timeout) {}

Redis::~Redis() { disconnect(); }

void Redis::disconnect() {
  if (ctx_) redisFree(ctx_);
  ctx_ = nullptr;
}

void Redis::set_timeout(std::chrono::milliseconds t) {
  timeout_ = t;
  if (ctx_) redisSetTimeout(ctx_, to_timeval(t));
}

void Redis::connect() {
  if (ctx_) return;
  redisContext* c = redisConnectWithTimeout(address_.host.c_str(), address_.port, to_timeval(timeout_));
  if (!c || c->err) {
    const std::string why = c ? c->errstr : "out of memory";
    if (c) redisFree(c);
    throw BrokerError(fmt::format("{}: {}", address_.url(), why));
  }
  redisSetTimeout(c, to_timeval(timeout_));
  ctx_ = c;
  if (!address_.password.empty()) {
    Reply r;
    try {
      r = address_.user.empty() ? command({"AUTH", address_.password})
                                : command({"AUTH", address_.user, address_.password});
    } catch (const BrokerAuthError&) {
      disconnect();
      throw BrokerAuthError(fmt::format("{}: the broker refused the credentials (wrong user or password)",
                                        address_.url()));
    }
    if (r.is_error()) {
      const std::string why(r.str());
      disconnect();
      throw BrokerAuthError(fmt::format("{}: the broker refused the credentials ({})", address_.url(), why));
    }
  }
}

Reply Redis::command(const std::vector<std::string_view>& args) {
  connect();
  std::vector<const char*> argv(args.size());
  std::vector<size_t> len(args.size());
  for (size_t i = 0; i < args.size(); ++i) {
    argv[i] = args[i].data();
    len[i] = args[i].size();
  }
  auto* raw = static_cast<redisReply*>(
      redisCommandArgv(ctx_, static_cast<int>(args.size()), argv.data(), len.data()));
  if (!raw) {
    const std::string why = ctx_->errstr;
    disconnect();
    throw BrokerError(fmt::format("{}: {}", address_.url(), why.empty() ? "connection lost" : why));
  }
  std::shared_ptr<redisReply> root(raw, [](redisReply* r) { freeReplyObject(r); });
  Reply reply(root, raw);
  if (reply.is_error() && refusal(reply.str())) {
    throw BrokerAuthError(fmt::format("{}: the broker refused {} ({})", address_.url(),
                                      args.empty() ? "" : std::string(args[0]), std::string(reply.str())));
  }
  return reply;
}

Reply Redis::checked(const std::vector<std::string_view>& args) {
  Reply r = command(args);
  if (r.is_error()) {
    throw BrokerError(fmt::format("{}: {} failed: {}", address_.url(), args.empty() ? "" : std::string(args[0]),
                                  std::string(r.str())));
  }
  return r;
}

}  // namespace coadm::edgecloud
