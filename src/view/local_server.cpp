#include "view/local_server.hpp"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

#include "core/error.hpp"

namespace coadm::view {

namespace {

constexpr size_t kMaxRequestBytes = 16 * 1024;
constexpr int kClientTimeoutMs = 5000;

void send_all(int fd, std::string_view data) {
  while (!data.empty()) {
    const ssize_t n = ::send(fd, data.data(), data.size(), MSG_NOSIGNAL);
    if (n <= 0) return;  // the client went away or stalled past its timeout
    data.remove_prefix(static_cast<size_t>(n));
  }
}

void reply(int fd, int code, const char* reason, std::string_view type, std::string_view body, bool head) {
  const std::string h = fmt::format(
      "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\n"
      "X-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
      code, reason, type, body.size());
  send_all(fd, h);
  if (!head) send_all(fd, body);
}

}  // namespace

LocalServer::LocalServer(int port, std::map<std::string, Resource> resources) : resources_(std::move(resources)) {
  if (port < 0 || port > 65535) throw UserError(fmt::format("--port {}: a port is 0 to 65535 (0: a free one)", port));
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw UserError(fmt::format("cannot open a socket: {}", std::strerror(errno)));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 16) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw UserError(fmt::format("--port {}: cannot listen on 127.0.0.1:{}: {}", port, port, why));
  }
  socklen_t len = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  port_ = ntohs(a.sin_port);
}

LocalServer::~LocalServer() {
  if (fd_ >= 0) ::close(fd_);
}

void LocalServer::serve(const std::atomic<bool>* stop) {
  while (!(stop && stop->load())) {
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, 200);
    if (r <= 0) continue;  // timeout, or EINTR from a stop signal
    const int client = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    timeval tv{kClientTimeoutMs / 1000, 0};
    ::setsockopt(client, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setsockopt(client, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    answer(client);
    ::close(client);
  }
}

void LocalServer::answer(int client) {
  std::string req;
  char buf[4096];
  size_t end = std::string::npos;
  while ((end = req.find("\r\n\r\n")) == std::string::npos && req.size() <= kMaxRequestBytes) {
    const ssize_t n = ::recv(client, buf, sizeof buf, 0);
    if (n <= 0) return;  // closed or timed out before a whole request
    req.append(buf, static_cast<size_t>(n));
  }
  if (end == std::string::npos || end > kMaxRequestBytes) {
    reply(client, 431, "Request Header Fields Too Large", "text/plain", "request too large\n", false);
    return;
  }
  ++answered_;
  const size_t sp1 = req.find(' ');
  const size_t sp2 = sp1 == std::string::npos ? sp1 : req.find(' ', sp1 + 1);
  const size_t eol = req.find("\r\n");
  if (sp1 == std::string::npos || sp2 == std::string::npos || sp2 > eol ||
      req.compare(sp2 + 1, 5, "HTTP/") != 0) {
    reply(client, 400, "Bad Request", "text/plain", "malformed request line\n", false);
    return;
  }
  const std::string method = req.substr(0, sp1);
  std::string path = req.substr(sp1 + 1, sp2 - sp1 - 1);
  if (const size_t q = path.find_first_of("?#"); q != std::string::npos) path.resize(q);
  const bool head = method == "HEAD";
  if (method != "GET" && !head) {
    reply(client, 405, "Method Not Allowed", "text/plain", "only GET and HEAD\n", false);
    return;
  }
  if (path == "/index.html") path = "/";
  const auto it = resources_.find(path);
  if (it == resources_.end()) {
    reply(client, 404, "Not Found", "text/plain", "not found\n", head);
    return;
  }
  reply(client, 200, "OK", it->second.content_type, it->second.body, head);
}

}  // namespace coadm::view
