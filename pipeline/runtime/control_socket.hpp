// The daemon's status and control socket: a Unix stream socket speaking JSON lines. Each
// request is one JSON object on one line, e.g. {"cmd":"status"}, {"cmd":"estop"},
// {"cmd":"repeat","map":"/var/lib/linenav/maps/hall"}; each reply is one JSON object on one
// line with "ok" (true/false) and either the result or "error". The server runs its own
// thread (never a pipeline thread) and serves many clients with poll().
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>

namespace linenav::pipeline {

class SocketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using RequestHandler = std::function<nlohmann::json(const nlohmann::json& request)>;

class ControlServer {
 public:
  // Binds `path` (removing a stale socket file first), chmod `mode`, and chgrp to `group`
  // when that group exists. Throws SocketError naming the path on failure.
  ControlServer(std::string path, RequestHandler handler, unsigned mode = 0660, const std::string& group = "linenav");
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] std::uint64_t requests() const noexcept { return requests_.load(std::memory_order_relaxed); }

 private:
  void run(std::stop_token stop);

  std::string path_;
  RequestHandler handler_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;  // eventfd that ends poll() at shutdown
  std::atomic<std::uint64_t> requests_{0};
  std::jthread thread_;
};

// Client side: one request, one reply. Throws SocketError with a message a person can act
// on ("linenavd is not running (no socket at ...)", "permission denied on ...").
[[nodiscard]] nlohmann::json requestOnce(const std::string& path, const nlohmann::json& request,
                                         double timeout_s = 2.0);

}  // namespace linenav::pipeline
