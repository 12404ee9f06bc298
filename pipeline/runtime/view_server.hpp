// SPDX-License-Identifier: MIT
// The live view's HTTP server: ready-made JPEG frames to any number of viewers (up to a cap)
// as an MJPEG stream, with nothing but POSIX sockets. It knows nothing of images: whoever
// draws the view publishes the encoded frame (live_view.hpp).
//
//   GET /              a small HTML page showing the stream (for a browser)
//   GET /stream.mjpg   multipart/x-mixed-replace; boundary=linenavframe: one JPEG part per
//                      published frame (ffplay, VLC, a browser's <img>, `linenavctl view`)
//   GET /frame.jpg     the newest frame once (waits for the first one), then closes
//   HEAD on each       the headers only
// Anything else is answered (400 malformed, 404 unknown path, 405 other methods, 431 header
// over max_request bytes, 408 no whole request within request_timeout_s) and closed.
//
// What it guarantees, whatever a viewer does: one I/O thread, non-blocking sockets, poll();
// no write ever waits for a viewer. Each viewer holds at most one frame (a shared reference
// to the published bytes, never a copy): while it is still taking one, newer frames replace
// each other and the ones it never got are counted as dropped. A viewer that takes no byte for
// client_timeout_s is closed (counted slow). At most max_clients connections: one more is
// answered 503 and closed at once. Publishing never blocks: it swaps a pointer under a mutex
// the I/O thread holds only for that swap, and wakes the thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "linenav/pipeline/runtime/server_counters.hpp"

namespace linenav::pipeline {

struct ViewServerOptions {
  std::string bind = "127.0.0.1";  // IPv4 address
  int port = 0;                    // 0: any free port (port() says which)
  int max_clients = 4;
  double client_timeout_s = 5.0;   // no byte taken for this long: closed
  double request_timeout_s = 5.0;  // no whole request line and headers within this: 408, closed
  std::size_t max_request = 8192;  // request line and headers, bytes
};

struct ViewServerStats {
  int clients = 0;  // connections open now
  int viewers = 0;  // of those, streaming or waiting for a frame
  std::uint64_t accepted = 0;
  std::uint64_t frames_published = 0;
  std::uint64_t frames_sent = 0;     // frames written whole to a viewer
  std::uint64_t frames_dropped = 0;  // frames a viewer never got because it was still taking an older one
  std::uint64_t slow_closed = 0;     // viewers closed for taking no byte for client_timeout_s
  std::uint64_t rejected = 0;        // connections over max_clients (503)
  std::uint64_t bad_requests = 0;    // 400, 404, 405, 408, 431
  std::uint64_t bytes_sent = 0;
};

class ViewServer {
 public:
  // Binds and listens; throws std::runtime_error naming the address, the port and why.
  explicit ViewServer(ViewServerOptions options);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  [[nodiscard]] int port() const noexcept { return port_; }
  [[nodiscard]] const std::string& bindAddress() const noexcept { return options_.bind; }
  // Any thread, never blocks: the newest frame (JPEG bytes).
  void publish(std::shared_ptr<const std::string> jpeg);
  // Viewers streaming or waiting for a frame: while 0 nobody needs one drawn.
  [[nodiscard]] int viewers() const noexcept { return counters_.load().viewers; }
  [[nodiscard]] ViewServerStats stats() const noexcept;

 private:
  struct Client;
  void run(std::stop_token stop);

  ViewServerOptions options_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;
  int port_ = 0;

  std::mutex latest_mutex_;  // latest_ and latest_seq_; held only to swap them
  std::shared_ptr<const std::string> latest_;
  std::uint64_t latest_seq_ = 0;

  // Written by the I/O thread; published_ by publish() (any thread).
  ServerCounters<ViewServerStats> counters_;
  std::atomic<std::uint64_t> published_{0};

  std::jthread thread_;
};

}  // namespace linenav::pipeline
