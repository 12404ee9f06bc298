// SPDX-License-Identifier: MIT
// Serial, TCP and file-descriptor transports; see transport.hpp.
#include "linenav/drivers/pioneer/transport.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

namespace linenav::pioneer {

namespace {

int pollMs(core::Duration timeout) noexcept {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count();
  if (ms <= 0) return timeout.count() > 0 ? 1 : 0;
  return ms > 60'000 ? 60'000 : static_cast<int>(ms);
}

std::string errnoText(int err) { return std::strerror(err); }

speed_t baudConstant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    default:
      throw TransportError("baud " + std::to_string(baud) +
                           " is not supported: use 9600, 19200, 38400, 57600, 115200 or 230400");
  }
}

}  // namespace

FdTransport::FdTransport(int fd, std::string address, bool exclusive) noexcept
    : fd_(fd), address_(std::move(address)), exclusive_(exclusive) {}

FdTransport::~FdTransport() {
  if (fd_ < 0) return;
  if (exclusive_) ::ioctl(fd_, TIOCNXCL);
  ::close(fd_);
}

IoResult FdTransport::read(std::span<std::uint8_t> buffer, core::Duration timeout) noexcept {
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, pollMs(timeout));
  if (r < 0) return errno == EINTR ? IoResult{IoStatus::kTimeout, 0, 0} : IoResult{IoStatus::kError, 0, errno};
  if (r == 0) return {IoStatus::kTimeout, 0, 0};
  const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
  if (n > 0) return {IoStatus::kOk, static_cast<std::size_t>(n), 0};
  if (n == 0) return {IoStatus::kClosed, 0, 0};
  if (errno == EAGAIN || errno == EINTR) return {IoStatus::kTimeout, 0, 0};
  // A pty whose other side is gone reads EIO; a reset socket ECONNRESET: both mean closed.
  if (errno == EIO || errno == ECONNRESET) return {IoStatus::kClosed, 0, errno};
  return {IoStatus::kError, 0, errno};
}

IoResult FdTransport::write(std::span<const std::uint8_t> bytes, core::Duration timeout) noexcept {
  const core::Timestamp deadline = core::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && errno == ENOTSOCK) {
      const ssize_t m = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (m > 0) {
        done += static_cast<std::size_t>(m);
        continue;
      }
      if (m < 0 && errno != EAGAIN && errno != EINTR) {
        return {errno == EIO ? IoStatus::kClosed : IoStatus::kError, done, errno};
      }
    } else if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
      return {(errno == EPIPE || errno == ECONNRESET) ? IoStatus::kClosed : IoStatus::kError, done, errno};
    }
    const core::Duration left = deadline - core::now();
    if (left <= core::Duration::zero()) return {IoStatus::kTimeout, done, 0};
    pollfd p{fd_, POLLOUT, 0};
    (void)::poll(&p, 1, pollMs(left));
  }
  return {IoStatus::kOk, done, 0};
}

void FdTransport::discardInput() noexcept {
  if (::isatty(fd_)) {
    ::tcflush(fd_, TCIFLUSH);
    return;
  }
  std::uint8_t sink[256];
  while (::recv(fd_, sink, sizeof sink, MSG_DONTWAIT) > 0) {
  }
}

std::unique_ptr<Transport> openSerial(const std::string& device, int baud) {
  const speed_t speed = baudConstant(baud);
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    switch (err) {
      case ENOENT:
        throw TransportError(device + ": no such device (is the robot's serial cable or USB adapter plugged in?)");
      case EACCES:
      case EPERM:
        throw TransportError(device + ": permission denied (add the user to the 'dialout' group, then log in again)");
      case EBUSY:
        throw TransportError(device + ": busy, opened exclusively by another process");
      default:
        throw TransportError(device + ": cannot open: " + errnoText(err));
    }
  }
  auto fail = [&](const std::string& what) {
    const int err = errno;
    ::close(fd);
    throw TransportError(device + ": " + what + ": " + errnoText(err));
  };
  if (!::isatty(fd)) {
    ::close(fd);
    throw TransportError(device + ": not a serial port (not a terminal device)");
  }
  // Exclusive: a second driver on the same line would interleave commands.
  if (::ioctl(fd, TIOCEXCL) != 0) fail("cannot get exclusive access (TIOCEXCL)");
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) fail("tcgetattr failed");
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) fail("cannot set baud");
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) fail("tcsetattr failed");
  ::tcflush(fd, TCIOFLUSH);
  return std::make_unique<FdTransport>(fd, device, true);
}

TcpAddress parseTcpAddress(const std::string& address) {
  const std::string prefix = "tcp:";
  const std::string bad = "robot address '" + address + "': expected tcp:HOST:PORT";
  if (address.rfind(prefix, 0) != 0) throw TransportError(bad);
  const std::string rest = address.substr(prefix.size());
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size()) throw TransportError(bad);
  TcpAddress a;
  a.host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), a.port);
  if (ec != std::errc() || ptr != port.data() + port.size() || a.port < 0 || a.port > 65535) {
    throw TransportError(bad + " (port '" + port + "' is not 0..65535)");
  }
  return a;
}

std::unique_ptr<Transport> openTcp(const std::string& host, int port, core::Duration timeout) {
  const std::string name = "tcp:" + host + ":" + std::to_string(port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int gai = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (gai != 0) throw TransportError(name + ": cannot resolve host: " + ::gai_strerror(gai));
  std::string last_error = "no address";
  for (addrinfo* ai = found; ai != nullptr; ai = ai->ai_next) {
    const int fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol);
    if (fd < 0) {
      last_error = errnoText(errno);
      continue;
    }
    int err = 0;
    if (::connect(fd, ai->ai_addr, ai->ai_addrlen) != 0) {
      err = errno;
      if (err == EINPROGRESS) {
        pollfd p{fd, POLLOUT, 0};
        const int r = ::poll(&p, 1, pollMs(timeout));
        if (r == 0) {
          err = ETIMEDOUT;
        } else {
          socklen_t len = sizeof err;
          ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        }
      }
    }
    if (err == 0) {
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      ::freeaddrinfo(found);
      return std::make_unique<FdTransport>(fd, name);
    }
    last_error = err == ETIMEDOUT ? "connection timed out" : errnoText(err);
    ::close(fd);
  }
  ::freeaddrinfo(found);
  throw TransportError(name + ": cannot connect: " + last_error);
}

std::unique_ptr<Transport> openTransport(const std::string& address, int baud, core::Duration connect_timeout) {
  if (address.rfind("tcp:", 0) == 0) {
    const TcpAddress a = parseTcpAddress(address);
    return openTcp(a.host, a.port, connect_timeout);
  }
  if (address.empty() || address.find(':') != std::string::npos) {
    throw TransportError("robot address '" + address +
                         "': expected a serial device such as /dev/ttyUSB0, or tcp:HOST:PORT");
  }
  return openSerial(address, baud);
}

}  // namespace linenav::pioneer
