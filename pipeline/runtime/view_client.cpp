// SPDX-License-Identifier: MIT
// The live view's client; see view_client.hpp.
#include "linenav/pipeline/runtime/view_client.hpp"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

namespace linenav::pipeline {

namespace {

constexpr std::size_t kMaxHeader = 16 * 1024;
constexpr std::size_t kMaxFrame = 32 * 1024 * 1024;

using Clock = std::chrono::steady_clock;

int remainingMs(Clock::time_point until) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count();
  return static_cast<int>(std::max<long long>(ms, 0));
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The value of header `name` (lower case) in a header block, or empty.
std::string headerValue(const std::string& block, const std::string& name) {
  const std::string l = lower(block);
  std::size_t p = 0;
  while ((p = l.find(name + ":", p)) != std::string::npos) {
    if (p == 0 || l[p - 1] == '\n') {
      std::size_t v = p + name.size() + 1;
      const std::size_t e = block.find_first_of("\r\n", v);
      while (v < block.size() && block[v] == ' ') ++v;
      return block.substr(v, (e == std::string::npos ? block.size() : e) - v);
    }
    p += name.size();
  }
  return {};
}

int connectTo(const HttpUrl& url, double timeout_s, const std::string& where) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(url.port);
  if (const int rc = ::getaddrinfo(url.host.c_str(), port.c_str(), &hints, &found); rc != 0 || found == nullptr) {
    throw SocketError("live view " + where + ": cannot resolve " + url.host + ": " + ::gai_strerror(rc));
  }
  const int fd = ::socket(found->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    ::freeaddrinfo(found);
    throw SocketError("live view " + where + ": socket: " + std::strerror(errno));
  }
  const int rc = ::connect(fd, found->ai_addr, found->ai_addrlen);
  ::freeaddrinfo(found);
  if (rc != 0 && errno != EINPROGRESS) {
    const int err = errno;
    ::close(fd);
    throw SocketError("live view " + where + ": cannot connect: " + std::strerror(err) +
                      (err == ECONNREFUSED ? " (is linenavd running with view.enabled?)" : ""));
  }
  pollfd p{fd, POLLOUT, 0};
  if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) != 1) {
    ::close(fd);
    throw SocketError("live view " + where + ": no connection within " + std::to_string(timeout_s) + " s");
  }
  int err = 0;
  socklen_t len = sizeof err;
  (void)::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
  if (err != 0) {
    ::close(fd);
    throw SocketError("live view " + where + ": cannot connect: " + std::strerror(err) +
                      (err == ECONNREFUSED ? " (is linenavd running with view.enabled?)" : ""));
  }
  return fd;
}

void sendAll(int fd, const std::string& bytes, double timeout_s, const std::string& where) {
  const auto until =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  std::size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    if (n > 0) {
      off += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      throw SocketError("live view " + where + ": send: " + std::strerror(errno));
    }
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, remainingMs(until)) != 1) throw SocketError("live view " + where + ": request not taken in time");
  }
}

std::string requestFor(const HttpUrl& url) {
  return "GET " + url.path + " HTTP/1.0\r\nHost: " + url.host + ":" + std::to_string(url.port) +
         "\r\nUser-Agent: linenavctl\r\n\r\n";
}

}  // namespace

HttpUrl parseHttpUrl(const std::string& url) {
  const std::string scheme = "http://";
  if (url.rfind(scheme, 0) != 0) throw SocketError("live view: " + url + " is not an http:// URL");
  HttpUrl u;
  const std::string rest = url.substr(scheme.size());
  const std::size_t slash = rest.find('/');
  const std::string authority = rest.substr(0, slash);
  u.path = slash == std::string::npos ? "/" : rest.substr(slash);
  const std::size_t colon = authority.rfind(':');
  u.host = authority.substr(0, colon);
  if (colon != std::string::npos) {
    const std::string port = authority.substr(colon + 1);
    if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
        std::stoi(port) < 1 || std::stoi(port) > 65535) {
      throw SocketError("live view: bad port in " + url);
    }
    u.port = std::stoi(port);
  }
  if (u.host.empty()) throw SocketError("live view: no host in " + url);
  return u;
}

MjpegReader::MjpegReader(const HttpUrl& url, double timeout_s)
    : timeout_s_(timeout_s), where_(url.host + ":" + std::to_string(url.port) + url.path) {
  fd_ = connectTo(url, timeout_s, where_);
  try {
    sendAll(fd_, requestFor(url), timeout_s, where_);
    const std::string status = readLine();
    if (status.find(" 200") == std::string::npos) throw SocketError("live view " + where_ + ": " + status);
    std::string header;
    for (std::string l = readLine(); !l.empty(); l = readLine()) header += l + "\n";
    const std::string type = headerValue(header, "content-type");
    const std::size_t b = lower(type).find("boundary=");
    if (lower(type).rfind("multipart/x-mixed-replace", 0) != 0 || b == std::string::npos) {
      throw SocketError("live view " + where_ + ": not an MJPEG stream (Content-Type: " + type + ")");
    }
    boundary_ = type.substr(b + 9);
    if (!boundary_.empty() && boundary_.front() == '"') boundary_ = boundary_.substr(1, boundary_.find('"', 1) - 1);
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

MjpegReader::~MjpegReader() {
  if (fd_ >= 0) ::close(fd_);
}

void MjpegReader::fill() {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout_s_ * 1000)) != 1) {
    throw SocketError("live view " + where_ + ": nothing received for " + std::to_string(timeout_s_) + " s");
  }
  char buf[64 * 1024];
  const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
  if (n == 0) throw SocketError("live view " + where_ + ": the server closed the stream");
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return;
    throw SocketError("live view " + where_ + ": recv: " + std::strerror(errno));
  }
  buffer_.append(buf, static_cast<std::size_t>(n));
}

std::string MjpegReader::readLine() {
  for (;;) {
    const std::size_t e = buffer_.find("\r\n");
    if (e != std::string::npos) {
      std::string line = buffer_.substr(0, e);
      buffer_.erase(0, e + 2);
      return line;
    }
    if (buffer_.size() > kMaxHeader) throw SocketError("live view " + where_ + ": header line too long");
    fill();
  }
}

std::string MjpegReader::next() {
  std::string line = readLine();
  while (line.empty()) line = readLine();  // the CRLF after the previous part
  if (line != "--" + boundary_)
    throw SocketError("live view " + where_ + ": expected the boundary, got " + line.substr(0, 80));
  std::string header;
  for (std::string l = readLine(); !l.empty(); l = readLine()) header += l + "\n";
  const std::string length = headerValue(header, "content-length");
  if (length.empty() || length.find_first_not_of("0123456789") != std::string::npos || length.size() > 9) {
    throw SocketError("live view " + where_ + ": a part without a valid Content-Length");
  }
  const std::size_t n = std::stoul(length);
  if (n > kMaxFrame) throw SocketError("live view " + where_ + ": a part of " + length + " bytes");
  while (buffer_.size() < n) fill();
  std::string frame = buffer_.substr(0, n);
  buffer_.erase(0, n);
  return frame;
}

std::string httpGet(const HttpUrl& url, double timeout_s) {
  const std::string where = url.host + ":" + std::to_string(url.port) + url.path;
  const int fd = connectTo(url, timeout_s, where);
  std::string in;
  try {
    sendAll(fd, requestFor(url), timeout_s, where);
    const auto until =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    char buf[64 * 1024];
    for (;;) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, remainingMs(until)) != 1) throw SocketError("live view " + where + ": no whole reply in time");
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n == 0) break;
      if (n < 0) {
        if (errno == EAGAIN || errno == EINTR) continue;
        throw SocketError("live view " + where + ": recv: " + std::strerror(errno));
      }
      in.append(buf, static_cast<std::size_t>(n));
      if (in.size() > kMaxFrame) throw SocketError("live view " + where + ": reply too large");
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  const std::size_t end = in.find("\r\n\r\n");
  if (end == std::string::npos) throw SocketError("live view " + where + ": no HTTP header in the reply");
  const std::string status = in.substr(0, in.find("\r\n"));
  if (status.find(" 200") == std::string::npos) throw SocketError("live view " + where + ": " + status);
  return in.substr(end + 4);
}

}  // namespace linenav::pipeline
