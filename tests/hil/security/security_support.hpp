// SPDX-License-Identifier: MIT
// What the security benches share: a raw socket client, linenavctl's timed estop and the
// figures it prints, the room map the fixture teaches, and a daemon driving it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.hpp"

namespace linenav::security {

using namespace std::chrono_literals;

// A raw client: connect, write bytes, read what comes back.
class RawClient {
 public:
  // Connects blocking (a full backlog makes it wait in the kernel), then optionally
  // switches to non-blocking I/O.
  explicit RawClient(const std::string& path, bool nonblocking = false) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      const int err = errno;
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error(std::string("connect: ") + std::strerror(err));
    }
    if (nonblocking) ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
  }
  ~RawClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;

  // Writes what the socket takes without blocking; returns the bytes written (-1: closed).
  ssize_t sendSome(const std::string& bytes) const {
    const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return 0;
    return n;
  }
  bool sendAll(const std::string& bytes, double timeout_s = 5.0) const {
    std::size_t done = 0;
    const Clock::time_point t0 = Clock::now();
    while (done < bytes.size() && secondsSince(t0) < timeout_s) {
      const ssize_t n = sendSome(bytes.substr(done));
      if (n < 0) return false;
      done += static_cast<std::size_t>(n);
      if (n == 0) std::this_thread::sleep_for(1ms);
    }
    return done == bytes.size();
  }
  // Lines until `count` arrived, the peer closed, or the timeout.
  std::vector<std::string> readLines(std::size_t count, double timeout_s = 5.0) {
    const Clock::time_point t0 = Clock::now();
    while (secondsSince(t0) < timeout_s) {
      std::size_t lines = static_cast<std::size_t>(std::count(buf_.begin(), buf_.end(), '\n'));
      if (lines >= count) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, MSG_DONTWAIT);
      if (n > 0) {
        buf_.append(chunk, static_cast<std::size_t>(n));
      } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
        closed_ = true;
        break;
      }
    }
    std::vector<std::string> out;
    std::size_t pos = 0;
    for (std::size_t nl; out.size() < count && (nl = buf_.find('\n', pos)) != std::string::npos; pos = nl + 1) {
      out.push_back(buf_.substr(pos, nl - pos));
    }
    buf_.erase(0, pos);
    return out;
  }
  // Seconds until the daemon closes the connection (reading and discarding), or -1.
  double secondsUntilClosed(double timeout_s) {
    const Clock::time_point t0 = Clock::now();
    while (secondsSince(t0) < timeout_s) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, MSG_DONTWAIT);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) return secondsSince(t0);
    }
    return -1.0;
  }
  [[nodiscard]] bool closed() const noexcept { return closed_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  int fd_ = -1;
  std::string buf_;
  bool closed_ = false;
};

// linenavctl --timing estop: the client's own connect-to-reply time, the process's wall time,
// and the time from before the process started to E_STOP arriving at the simulated robot.
struct EstopTiming {
  double request_ms = -1.0;
  double wall_ms = -1.0;
  double robot_ms = -1.0;
  int code = -1;
  std::string note;  // when no E_STOP was seen: the robot's link and the daemon's answer
};
EstopTiming timedEstop(const DaemonProcess& d);

double median(std::vector<double> v);

// The target is 50 ms (issue 16) on an otherwise quiet machine. The suite runs on shared
// 2-core machines whose load can reach 30, where a process that is only woken needs tens of
// milliseconds to get a CPU. So each test first times estop with no hostile client
// (`quiet`, then released) and holds the median under hostile load to the quiet median plus
// the 50 ms: a server that blocks behind its clients is slow on every call, while the
// machine's own slowness is in both. Each call only has to stay under 250 ms more than the
// slowest quiet one (the old server took 1-20 s under the same loads). Both sets of figures
// are printed.
inline constexpr double kEstopTargetMs = 50.0;
inline constexpr double kEstopEachMs = 250.0;

void expectFastEstops(const std::vector<EstopTiming>& runs, const std::vector<EstopTiming>& quiet);

// Joins the hostile threads whatever happens in the test body.
struct Joiner {
  std::atomic<bool>& stop;
  std::vector<std::thread>& threads;
  ~Joiner() {
    stop = true;
    for (std::thread& t : threads) {
      if (t.joinable()) t.join();
    }
  }
};

// Prints the timings' medians and maxima (and records the slowest request for the XML report).
void report(const char* what, const std::vector<EstopTiming>& runs);

// Estop timed with no hostile client, then released, so that the first estop under load
// still trips the latch.
std::vector<EstopTiming> quietEstops(const DaemonProcess& d);

void raiseFileLimit();

// The taught room map, built by the fixture test (ctest fixture hil_room_map; the daemon's
// fault tests use it too).
inline const std::string kMap = LINENAV_HIL_ROOM_MAP;

// A daemon repeating the room map (map_root its folder, real-time threads), once it drives.
std::unique_ptr<DaemonProcess> drivingDaemon(const std::string& name, const DaemonOptions& o = {});

}  // namespace linenav::security
