// SPDX-License-Identifier: MIT
// The live view's HTTP server; see view_server.hpp for what it guarantees.
#include "linenav/pipeline/runtime/view_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <list>
#include <stdexcept>
#include <vector>

#include "linenav/core/clock.hpp"

namespace linenav::pipeline {

namespace {

using namespace std::chrono_literals;

constexpr const char* kBoundary = "linenavframe";
constexpr int kPollMs = 50;
constexpr int kAcceptsPerPass = 16;

const char* const kIndexPage =
    "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>linenav live view</title></head>"
    "<body style=\"margin:0;background:#111\"><img src=\"/stream.mjpg\" style=\"max-width:100%\" "
    "alt=\"linenav live view\"></body></html>\n";

std::string plainReply(const std::string& status, const std::string& body, const std::string& extra = {}) {
  return "HTTP/1.0 " + status +
         "\r\nContent-Type: text/plain; charset=utf-8\r\nContent-Length: " + std::to_string(body.size()) + "\r\n" +
         extra + "Connection: close\r\n\r\n" + body;
}

void sendBestEffort(int fd, const std::string& bytes) {
  (void)::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

}  // namespace

struct ViewServer::Client {
  enum class State : std::uint8_t { request, stream, single, closing };
  int fd = -1;
  State state = State::request;
  bool head_only = false;
  bool started = false;  // a stream's response header is on its way
  std::string in;
  core::Timestamp connected{};
  core::Timestamp progress{};  // last byte taken, or when the current write began
  // The current write: prefix, then the frame (shared, never copied), then suffix.
  std::string prefix;
  std::shared_ptr<const std::string> frame;
  std::string suffix;
  std::size_t offset = 0;
  std::uint64_t seq = 0;  // the last frame begun

  [[nodiscard]] std::size_t total() const noexcept {
    return prefix.size() + (frame ? frame->size() : 0) + suffix.size();
  }
  [[nodiscard]] bool writing() const noexcept { return offset < total(); }
  [[nodiscard]] bool viewer() const noexcept { return state == State::stream || state == State::single; }
};

ViewServer::ViewServer(ViewServerOptions options) : options_(std::move(options)) {
  const std::string where = options_.bind + ":" + std::to_string(options_.port);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(options_.port));
  if (::inet_pton(AF_INET, options_.bind.c_str(), &addr.sin_addr) != 1) {
    throw std::runtime_error("live view: " + options_.bind + " is not an IPv4 address");
  }
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw std::runtime_error("live view: socket: " + std::string(std::strerror(errno)));
  const int one = 1;
  (void)::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listen_fd_, 16) != 0) {
    const int err = errno;
    ::close(listen_fd_);
    throw std::runtime_error("live view: cannot listen on " + where + ": " + std::strerror(err) +
                             (err == EADDRINUSE ? " (view.port: another process has it; 0 takes any free port)" : ""));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  (void)::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) {
    ::close(listen_fd_);
    throw std::runtime_error("live view: eventfd: " + std::string(std::strerror(errno)));
  }
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

ViewServer::~ViewServer() {
  thread_.request_stop();
  const std::uint64_t one = 1;
  (void)::write(wake_fd_, &one, sizeof one);
  if (thread_.joinable()) thread_.join();
  ::close(wake_fd_);
  ::close(listen_fd_);
}

void ViewServer::publish(std::shared_ptr<const std::string> jpeg) {
  {
    const std::lock_guard<std::mutex> lock(latest_mutex_);
    latest_ = std::move(jpeg);
    ++latest_seq_;
  }
  published_.fetch_add(1, std::memory_order_relaxed);
  const std::uint64_t one = 1;
  (void)::write(wake_fd_, &one, sizeof one);
}

ViewServerStats ViewServer::stats() const noexcept {
  ViewServerStats s = counters_.load();
  s.frames_published = published_.load(std::memory_order_relaxed);
  return s;
}

void ViewServer::run(std::stop_token stop) {
  std::list<Client> clients;
  std::vector<pollfd> fds;
  std::vector<Client*> polled;
  const auto client_timeout = core::fromSeconds(options_.client_timeout_s);
  const auto request_timeout = core::fromSeconds(options_.request_timeout_s);

  const auto refuse = [this](Client& c, const std::string& reply) {
    counters_.add(&ViewServerStats::bad_requests);
    sendBestEffort(c.fd, reply);
    c.state = Client::State::closing;
  };
  // A whole request in c.in: what it asks for.
  const auto onRequest = [&](Client& c, std::uint64_t latest_seq) {
    const std::size_t eol = c.in.find_first_of("\r\n");
    const std::string line = c.in.substr(0, eol);
    const std::size_t sp1 = line.find(' ');
    const std::size_t sp2 = sp1 == std::string::npos ? std::string::npos : line.find(' ', sp1 + 1);
    if (sp1 == std::string::npos || sp2 == std::string::npos || line.compare(sp2 + 1, 5, "HTTP/") != 0) {
      refuse(c, plainReply("400 Bad Request", "malformed request line\n"));
      return;
    }
    const std::string method = line.substr(0, sp1);
    std::string target = line.substr(sp1 + 1, sp2 - sp1 - 1);
    if (const std::size_t q = target.find('?'); q != std::string::npos) target.resize(q);
    if (method != "GET" && method != "HEAD") {
      refuse(c, plainReply("405 Method Not Allowed", "only GET and HEAD\n", "Allow: GET, HEAD\r\n"));
      return;
    }
    c.head_only = method == "HEAD";
    c.progress = core::now();
    if (target == "/" || target == "/index.html") {
      const std::string page = kIndexPage;
      c.prefix = "HTTP/1.0 200 OK\r\nContent-Type: text/html; charset=utf-8\r\nContent-Length: " +
                 std::to_string(page.size()) + "\r\nConnection: close\r\n\r\n" + (c.head_only ? std::string() : page);
      c.offset = 0;
      c.state = Client::State::closing;  // closed once written
      return;
    }
    if (target == "/stream.mjpg") {
      const std::string header = std::string("HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=") +
                                 kBoundary + "\r\nCache-Control: no-cache, no-store\r\nPragma: no-cache\r\n" +
                                 "Connection: close\r\n\r\n";
      if (c.head_only) {
        c.prefix = header;
        c.offset = 0;
        c.state = Client::State::closing;
        return;
      }
      c.state = Client::State::stream;
      c.prefix = header;  // at once: the viewer knows it is served before the first frame
      c.offset = 0;
      c.started = true;
      c.seq = latest_seq > 0 ? latest_seq - 1 : 0;
      return;
    }
    if (target == "/frame.jpg") {
      c.state = Client::State::single;
      c.seq = latest_seq > 0 ? latest_seq - 1 : 0;
      return;
    }
    refuse(c, plainReply("404 Not Found", "the live view serves /, /stream.mjpg and /frame.jpg\n"));
  };

  while (!stop.stop_requested()) {
    fds.clear();
    polled.clear();
    fds.push_back({listen_fd_, POLLIN, 0});
    fds.push_back({wake_fd_, POLLIN, 0});
    for (Client& c : clients) {
      short events = POLLIN;  // requests; and a viewer's hang-up
      if (c.writing()) events |= POLLOUT;
      fds.push_back({c.fd, events, 0});
      polled.push_back(&c);
    }
    (void)::poll(fds.data(), fds.size(), kPollMs);
    const core::Timestamp now = core::now();
    if ((fds[1].revents & POLLIN) != 0) {
      std::uint64_t n = 0;
      (void)::read(wake_fd_, &n, sizeof n);
    }
    std::shared_ptr<const std::string> latest;
    std::uint64_t latest_seq = 0;
    {
      const std::lock_guard<std::mutex> lock(latest_mutex_);
      latest = latest_;
      latest_seq = latest_seq_;
    }

    // Input: requests, and the end of a viewer's connection.
    for (std::size_t i = 0; i < polled.size(); ++i) {
      Client& c = *polled[i];
      const short re = fds[i + 2].revents;
      if ((re & (POLLERR | POLLNVAL)) != 0) {
        c.state = Client::State::closing;
        c.offset = c.total();
        continue;
      }
      if ((re & (POLLIN | POLLHUP)) == 0) continue;
      char buf[4096];
      const ssize_t n = ::recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
        c.state = Client::State::closing;  // the viewer has gone
        c.offset = c.total();
        continue;
      }
      if (n < 0 || c.state != Client::State::request) continue;  // a viewer's further bytes are ignored
      c.in.append(buf, static_cast<std::size_t>(n));
      const std::size_t end = std::min(c.in.find("\r\n\r\n"), c.in.find("\n\n"));
      if (end == std::string::npos) {
        if (c.in.size() > options_.max_request) {
          refuse(c, plainReply("431 Request Header Fields Too Large",
                               "request over " + std::to_string(options_.max_request) + " bytes\n"));
        }
        continue;
      }
      onRequest(c, latest_seq);
    }

    // New connections, up to the cap.
    for (int k = 0; k < kAcceptsPerPass && (fds[0].revents & POLLIN) != 0; ++k) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) break;
      counters_.add(&ViewServerStats::accepted);
      if (static_cast<int>(clients.size()) >= options_.max_clients) {
        counters_.add(&ViewServerStats::rejected);
        sendBestEffort(fd,
                       plainReply("503 Service Unavailable",
                                  "the live view has " + std::to_string(options_.max_clients) + " viewers already\n",
                                  "Retry-After: 5\r\n"));
        ::close(fd);
        continue;
      }
      Client& c = clients.emplace_back();
      c.fd = fd;
      c.connected = now;
      c.progress = now;
    }

    // Frames to begin, bytes to write, time-outs.
    for (Client& c : clients) {
      if (c.state == Client::State::request && now - c.connected > request_timeout) {
        refuse(c, plainReply("408 Request Timeout", "no whole request within the time allowed\n"));
        continue;
      }
      if (c.viewer() && !c.writing() && latest && latest_seq > c.seq) {
        if (c.state == Client::State::stream) {
          if (c.seq > 0 && latest_seq > c.seq + 1)
            counters_.add(&ViewServerStats::frames_dropped, latest_seq - c.seq - 1);
          const std::string part = std::string("--") + kBoundary +
                                   "\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(latest->size()) +
                                   "\r\n\r\n";
          c.prefix = part;
          c.suffix = "\r\n";
        } else {
          c.prefix =
              "HTTP/1.0 200 OK\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(latest->size()) +
              "\r\nCache-Control: no-cache, no-store\r\nConnection: close\r\n\r\n";
          c.suffix.clear();
        }
        c.frame = c.head_only ? nullptr : latest;
        c.seq = latest_seq;
        c.offset = 0;
        c.progress = now;
      }
      if (c.writing()) {
        iovec iov[3];
        int n_iov = 0;
        std::size_t skip = c.offset;
        const auto add = [&](const char* data, std::size_t size) {
          if (skip >= size) {
            skip -= size;
            return;
          }
          iov[n_iov++] = {const_cast<char*>(data) + skip, size - skip};
          skip = 0;
        };
        add(c.prefix.data(), c.prefix.size());
        if (c.frame) add(c.frame->data(), c.frame->size());
        add(c.suffix.data(), c.suffix.size());
        msghdr msg{};
        msg.msg_iov = iov;
        msg.msg_iovlen = static_cast<std::size_t>(n_iov);
        const ssize_t n = ::sendmsg(c.fd, &msg, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) {
          c.offset += static_cast<std::size_t>(n);
          c.progress = now;
          counters_.add(&ViewServerStats::bytes_sent, static_cast<std::uint64_t>(n));
          if (!c.writing()) {
            if (c.frame) counters_.add(&ViewServerStats::frames_sent);
            c.frame.reset();  // the viewer holds no frame it has taken
            if (c.state == Client::State::single) c.state = Client::State::closing;
          }
        } else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
          c.state = Client::State::closing;
          c.offset = c.total();
        }
        if (c.writing() && now - c.progress > client_timeout) {
          counters_.add(&ViewServerStats::slow_closed);
          // The frames published since the one it could not take: it never got them.
          if (c.state == Client::State::stream && latest_seq > c.seq) {
            counters_.add(&ViewServerStats::frames_dropped, latest_seq - c.seq);
          }
          c.state = Client::State::closing;
          c.offset = c.total();
        }
      }
    }

    // Close what is finished.
    int viewers = 0;
    for (auto it = clients.begin(); it != clients.end();) {
      if (it->state == Client::State::closing && !it->writing()) {
        ::close(it->fd);
        it = clients.erase(it);
        continue;
      }
      if (it->viewer()) ++viewers;
      ++it;
    }
    counters_.set(&ViewServerStats::clients, static_cast<int>(clients.size()));
    counters_.set(&ViewServerStats::viewers, viewers);
  }
  for (Client& c : clients) ::close(c.fd);
  counters_.set(&ViewServerStats::clients, 0);
  counters_.set(&ViewServerStats::viewers, 0);
}

}  // namespace linenav::pipeline
