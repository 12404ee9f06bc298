// SPDX-License-Identifier: MIT
// The client side of linenavd's control socket (JSON lines over a Unix stream socket; the
// protocol is in control_socket.hpp): one request, one reply, every step bounded in time.
// linenavctl is built on it; it needs only POSIX and nlohmann_json (no OpenCV, no pipeline),
// so it can become a library of its own.
//
// Each failure is a SocketError that says which step failed and what to do about it:
//   "linenavd is not running (no socket at /run/linenav/linenavd.sock)"
//   "permission denied on ... (join the linenav group, or run as its owner)"
//   "linenavd did not accept the connection on ... within 2.0 s (busy or hung)"
//   "linenavd did not take the request on ... within 2.0 s"
//   "linenavd did not answer on ... within 5.0 s (the request was sent)"
#pragma once

#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>

namespace linenav::pipeline {

class SocketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ClientTimeouts {
  double connect_s = 2.0;  // until the daemon accepts the connection
  double send_s = 2.0;     // until the request is written
  double reply_s = 5.0;    // from the request sent to the whole reply line received
};

// How long each step of the last request took, in milliseconds.
struct ClientTiming {
  double connect_ms = 0.0;
  double send_ms = 0.0;
  double reply_ms = 0.0;
  [[nodiscard]] double totalMs() const noexcept { return connect_ms + send_ms + reply_ms; }
};

class ControlClient {
 public:
  explicit ControlClient(std::string socket_path, ClientTimeouts timeouts = {});

  // Sends one request on a fresh connection and returns the reply object. Throws SocketError.
  [[nodiscard]] nlohmann::json request(const nlohmann::json& request);
  [[nodiscard]] const ClientTiming& lastTiming() const noexcept { return timing_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
  ClientTimeouts timeouts_;
  ClientTiming timing_;
};

// One request with every step bounded by timeout_s.
[[nodiscard]] nlohmann::json requestOnce(const std::string& path, const nlohmann::json& request,
                                         double timeout_s = 2.0);

// A reply as one line: the JSON with any invalid UTF-8 replaced (U+FFFD), never thrown over.
[[nodiscard]] std::string dumpLine(const nlohmann::json& j);

}  // namespace linenav::pipeline
