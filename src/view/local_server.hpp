// A small HTTP/1.1 server of fixed resources on 127.0.0.1 (loopback only):
// what `coadm view` serves its page with. GET and HEAD of the known paths;
// 404 for others, 405 for other methods, 400 for a request it cannot read.
// One connection at a time, each closed after its answer; a client that
// stalls is dropped after a few seconds.
#pragma once

#include <atomic>
#include <map>
#include <string>

namespace coadm::view {

struct Resource {
  std::string content_type;
  std::string body;
};

class LocalServer {
 public:
  // Binds 127.0.0.1:port (0: a free port); throws UserError naming the port
  // when it cannot. Paths are absolute ("/", "/data.json").
  LocalServer(int port, std::map<std::string, Resource> resources);
  ~LocalServer();
  LocalServer(const LocalServer&) = delete;
  LocalServer& operator=(const LocalServer&) = delete;

  int port() const { return port_; }
  // Answers requests until *stop is set (checked every 200 ms).
  void serve(const std::atomic<bool>* stop);
  int answered() const { return answered_; }

 private:
  void answer(int client);
  int fd_ = -1, port_ = 0, answered_ = 0;
  std::map<std::string, Resource> resources_;
};

}  // namespace coadm::view
