// SPDX-License-Identifier: MIT
// The control socket's client; see control_client.hpp.
#include "linenav/pipeline/runtime/control_client.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace linenav::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

// A reply longer than this is not linenavd's.
constexpr std::size_t kMaxReply = 4 * 1024 * 1024;

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

int msLeft(Clock::time_point until) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count();
  return left <= 0 ? 0 : static_cast<int>(left);
}

Clock::time_point after(double s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

class Fd {
 public:
  explicit Fd(int fd) noexcept : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const noexcept { return fd_; }

 private:
  int fd_;
};

}  // namespace

std::string dumpLine(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

ControlClient::ControlClient(std::string socket_path, ClientTimeouts timeouts)
    : path_(std::move(socket_path)), timeouts_(timeouts) {}

nlohmann::json ControlClient::request(const nlohmann::json& req) {
  timing_ = {};
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path)) {
    throw SocketError("socket path too long (" + std::to_string(path_.size()) + " bytes): " + path_);
  }
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);

  // Connect blocking, bounded by SO_SNDTIMEO: a Unix socket's connect() waits on a full
  // backlog for that long, queued fairly with other connecting clients, where a
  // non-blocking one would fail at once and have to poll.
  const Clock::time_point t0 = Clock::now();
  Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (fd.get() < 0) throw SocketError(std::string("cannot create a Unix socket: ") + std::strerror(errno));
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(timeouts_.connect_s);
  tv.tv_usec = static_cast<suseconds_t>((timeouts_.connect_s - std::floor(timeouts_.connect_s)) * 1e6);
  if (tv.tv_sec == 0 && tv.tv_usec == 0) tv.tv_usec = 1000;
  (void)::setsockopt(fd.get(), SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int err = errno;
    if (err == ENOENT) throw SocketError("linenavd is not running (no socket at " + path_ + ")");
    if (err == ECONNREFUSED) throw SocketError("linenavd is not running (stale socket at " + path_ + ")");
    if (err == EACCES || err == EPERM) {
      throw SocketError("permission denied on " + path_ + " (join the linenav group, or run as its owner)");
    }
    if (err == EAGAIN || err == ETIMEDOUT || err == EINTR) {
      throw SocketError("linenavd did not accept the connection on " + path_ + " within " +
                        seconds(timeouts_.connect_s) + " (busy or hung)");
    }
    throw SocketError("cannot connect to " + path_ + ": " + std::strerror(err));
  }
  timing_.connect_ms = msSince(t0);
  (void)::fcntl(fd.get(), F_SETFL, ::fcntl(fd.get(), F_GETFL) | O_NONBLOCK);

  const Clock::time_point t1 = Clock::now();
  const Clock::time_point send_until = after(timeouts_.send_s);
  const std::string line = dumpLine(req);
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::send(fd.get(), line.data() + done, line.size() - done, MSG_NOSIGNAL);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN) {
      throw SocketError("linenavd closed " + path_ + " before the request was sent (" + std::strerror(errno) + ")");
    }
    pollfd p{fd.get(), POLLOUT, 0};
    if (::poll(&p, 1, msLeft(send_until)) <= 0 && msLeft(send_until) == 0) {
      throw SocketError("linenavd did not take the request on " + path_ + " within " + seconds(timeouts_.send_s));
    }
  }
  timing_.send_ms = msSince(t1);

  const Clock::time_point t2 = Clock::now();
  const Clock::time_point reply_until = after(timeouts_.reply_s);
  std::string buf;
  std::size_t newline = std::string::npos;
  while ((newline = buf.find('\n')) == std::string::npos) {
    pollfd p{fd.get(), POLLIN, 0};
    const int r = ::poll(&p, 1, msLeft(reply_until));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      throw SocketError("linenavd did not answer on " + path_ + " within " + seconds(timeouts_.reply_s) +
                        " (the request was sent)");
    }
    char chunk[8192];
    const ssize_t n = ::recv(fd.get(), chunk, sizeof chunk, 0);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if (n <= 0) throw SocketError("linenavd closed " + path_ + " without answering");
    buf.append(chunk, static_cast<std::size_t>(n));
    if (buf.size() > kMaxReply) throw SocketError("the reply on " + path_ + " is longer than 4 MiB: not linenavd's");
  }
  timing_.reply_ms = msSince(t2);
  try {
    nlohmann::json reply = nlohmann::json::parse(buf.substr(0, newline));
    if (!reply.is_object()) throw SocketError("the reply on " + path_ + " is not a JSON object");
    return reply;
  } catch (const nlohmann::json::exception& e) {
    throw SocketError("the reply on " + path_ + " is not JSON (" + std::string(e.what()) + ")");
  }
}

nlohmann::json requestOnce(const std::string& path, const nlohmann::json& request, double timeout_s) {
  ControlClient client(path, ClientTimeouts{timeout_s, timeout_s, timeout_s});
  return client.request(request);
}

}  // namespace linenav::pipeline
