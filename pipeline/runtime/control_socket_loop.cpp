// SPDX-License-Identifier: MIT
// The control socket's I/O thread: poll(), accept with the client cap and the EMFILE reserve,
// reading bounded lines, writing without waiting, and closing idle, finished and slow
// clients (control_socket.hpp says what it guarantees).
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>

#include "linenav/core/clock.hpp"
#include "linenav/pipeline/runtime/control_socket.hpp"

#ifndef SO_PEERGROUPS
#define SO_PEERGROUPS 59  // Linux 4.13; older headers lack the name
#endif

namespace linenav::pipeline {

namespace {

using namespace std::chrono_literals;

// Per pass of the loop, so that no client (a flood of pipelined lines, a 10 MB line) holds
// the loop for long: every other client, and the next estop, waits one pass at most.
constexpr std::size_t kReadPerPass = 64 * 1024;
constexpr int kLinesPerPass = 4;
constexpr int kAcceptsPerPass = 64;
constexpr core::Duration kListenRest = 100ms;
// A client this young that has not been answered yet is closed to make room only when no
// other can be: it has had no chance to be useful.
constexpr core::Duration kFresh = 500ms;

std::string errnoText(int err) {
  return std::strerror(err);
}

Peer peerOf(int fd) {
  Peer p;
  ucred cred{};
  socklen_t len = sizeof cred;
  if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
    p.uid = cred.uid;
    p.gid = cred.gid;
    p.pid = cred.pid;
  }
  std::vector<gid_t> groups(32);
  for (int attempt = 0; attempt < 3; ++attempt) {
    socklen_t bytes = static_cast<socklen_t>(groups.size() * sizeof(gid_t));
    if (::getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &bytes) == 0) {
      groups.resize(bytes / sizeof(gid_t));
      p.groups = std::move(groups);
      break;
    }
    if (errno != ERANGE) break;
    groups.resize(bytes / sizeof(gid_t) + 1);
  }
  return p;
}

void sendBestEffort(int fd, const std::string& line) {
  (void)::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

}  // namespace

void ControlServer::run(std::stop_token stop) {
  std::map<std::uint64_t, Client> clients;
  std::uint64_t next_id = 1;
  std::vector<pollfd> fds;
  std::vector<std::uint64_t> ids;
  core::Timestamp listen_rest_until{};
  const core::Duration idle_timeout = core::fromSeconds(options_.idle_timeout_s);

  auto closeClient = [&](std::map<std::uint64_t, Client>::iterator it) {
    ::close(it->second.fd);
    return clients.erase(it);
  };
  auto flush = [&](Client& c, core::Timestamp now) {
    while (!c.out.empty() && !c.dead) {
      const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        c.out.erase(0, static_cast<std::size_t>(n));
        c.last_activity = now;
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
      c.dead = true;
    }
  };
  auto readFrom = [&](Client& c, core::Timestamp now) {
    std::size_t got = 0;
    char chunk[16384];
    while (got < kReadPerPass && !c.read_closed && !c.dead) {
      const ssize_t n = ::recv(c.fd, chunk, sizeof chunk, MSG_DONTWAIT);
      if (n > 0) {
        c.in.append(chunk, static_cast<std::size_t>(n));
        got += static_cast<std::size_t>(n);
        c.last_activity = now;
        continue;
      }
      if (n == 0) {
        c.read_closed = true;
      } else if (errno == EINTR) {
        continue;
      } else if (errno != EAGAIN && errno != EWOULDBLOCK) {
        c.dead = true;
      }
      break;
    }
    const std::size_t newline = c.in.find('\n');
    const std::size_t line_length = newline == std::string::npos ? c.in.size() : newline;
    if (line_length > options_.max_line && !c.close_after_flush) {
      counters_.add(&ServerStatus::oversized);
      reply(c,
            errorReply("request longer than " + std::to_string(options_.max_line) +
                       " bytes without a newline; connection closed"),
            "", true);
      c.in.clear();
      c.close_after_flush = true;
    }
  };
  // Answers up to kLinesPerPass of the client's lines and sends what it can.
  auto serve = [&](Client& c, core::Timestamp now) {
    try {
      for (int n = 0; n < kLinesPerPass && !c.in_flight && !c.close_after_flush && !c.dead; ++n) {
        const std::size_t newline = c.in.find('\n');
        if (newline == std::string::npos) break;
        const std::string line = c.in.substr(0, newline);
        c.in.erase(0, newline + 1);
        onLine(c, line);
      }
    } catch (const std::exception& e) {
      logError(std::string("client of uid ") + std::to_string(c.peer.uid) + ": " + e.what());
      c.dead = true;
    }
    flush(c, now);
  };
  // Closes a client to make room, in this order: one that leaves replies unread (slow or
  // hostile); the one idle longest; and only then one that connected less than kFresh ago
  // and has not been answered yet (its first line still on the way). So a client that has
  // just connected (an estop) goes last, even while busy clients are more recently active than it. Clients with a
  // request in flight are never closed (at most max_queued + 1). False when none can be.
  auto evictOldest = [&](const char* why) {
    const core::Timestamp now = core::now();
    const auto rank = [&](const Client& c) {
      if (!c.out.empty()) return 0;
      return c.served == 0 && now - c.accepted_at < kFresh ? 2 : 1;
    };
    const auto& since = [](const Client& c) -> const core::Timestamp& { return c.last_activity; };
    auto oldest = clients.end();
    for (auto it = clients.begin(); it != clients.end(); ++it) {
      if (it->second.in_flight) continue;
      if (oldest == clients.end()) {
        oldest = it;
        continue;
      }
      const int r = rank(it->second);
      const int best = rank(oldest->second);
      if (r < best || (r == best && since(it->second) < since(oldest->second))) oldest = it;
    }
    if (oldest == clients.end()) return false;
    sendBestEffort(oldest->second.fd, dumpLine(errorReply(why)));
    closeClient(oldest);
    counters_.add(&ServerStatus::evicted);
    return true;
  };
  auto accept = [&](core::Timestamp now) {
    for (int i = 0; i < kAcceptsPerPass; ++i) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (fd < 0) {
        const int err = errno;
        if (err == EAGAIN || err == EWOULDBLOCK) return;
        if (err == EINTR || err == ECONNABORTED) continue;
        if (err == EMFILE || err == ENFILE || err == ENOBUFS || err == ENOMEM) {
          counters_.add(&ServerStatus::fd_exhausted);
          // First make room the way the client cap does: the client idle longest goes, and
          // the next accept takes its descriptor (an estop still gets in).
          if (evictOldest("closed: linenavd is out of file descriptors (idle longest)")) continue;
          // Nobody to close: free the reserved descriptor to take the client off the queue
          // and tell it why, then rest, so a queue we cannot serve does not spin the loop.
          if (reserve_fd_ >= 0) {
            ::close(reserve_fd_);
            reserve_fd_ = -1;
            const int victim = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
            if (victim >= 0) {
              sendBestEffort(victim, dumpLine(errorReply("linenavd has no file descriptor left; try again")));
              ::close(victim);
            }
            reserve_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
          }
          listen_rest_until = now + kListenRest;
          logError("accept: " + errnoText(err) + "; resting the listening socket for 100 ms");
          return;
        }
        logError("accept: " + errnoText(err));
        return;
      }
      if (static_cast<int>(clients.size()) >= options_.max_clients &&
          !evictOldest("closed to make room for a new client (idle longest)")) {
        sendBestEffort(fd, dumpLine(errorReply("too many clients; try again")));
        ::close(fd);
        counters_.add(&ServerStatus::evicted);
        continue;
      }
      Client c;
      c.fd = fd;
      c.id = next_id++;
      c.peer = peerOf(fd);
      c.last_activity = now;
      c.accepted_at = now;
      counters_.add(&ServerStatus::accepted);
      Client& added = clients.emplace(c.id, std::move(c)).first->second;
      // A client that sent at once (linenavctl's estop, a status probe) is answered before the
      // next accept: later accepts in this pass may have to close clients to make room, and a
      // one-shot client must not be closed between its request and its reply.
      readFrom(added, now);
      serve(added, now);
    }
  };

  while (!stop.stop_requested()) {
    try {
      core::Timestamp now = core::now();
      fds.clear();
      ids.clear();
      const bool listening = now >= listen_rest_until;
      fds.push_back({listening ? listen_fd_ : -1, POLLIN, 0});
      fds.push_back({wake_fd_, POLLIN, 0});
      fds.push_back({done_fd_, POLLIN, 0});
      core::Duration wait = 500ms;
      if (!listening) wait = std::min(wait, listen_rest_until - now);
      for (auto& [id, c] : clients) {
        const bool has_line = c.in.find('\n') != std::string::npos;
        short events = 0;
        if (!c.in_flight && !c.read_closed && !c.close_after_flush && !has_line) events |= POLLIN;
        if (!c.out.empty()) events |= POLLOUT;
        if (!c.in_flight && has_line && !c.close_after_flush) wait = core::Duration::zero();  // lines to serve
        // A client we do not want to hear from is left out of poll() entirely: a hang-up
        // would otherwise be reported on every pass.
        fds.push_back({events != 0 ? c.fd : -1, events, 0});
        ids.push_back(id);
        if (!c.in_flight) wait = std::min(wait, std::max(core::Duration::zero(), c.last_activity + idle_timeout - now));
      }
      const int timeout_ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(wait).count()) +
                             (wait > core::Duration::zero() ? 1 : 0);
      if (::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
        logError("poll: " + errnoText(errno));
        core::sleepUntil(core::now() + 10ms);
        continue;
      }
      now = core::now();
      std::uint64_t drained = 0;
      if (fds[1].revents & POLLIN) (void)!::read(wake_fd_, &drained, sizeof drained);
      if (fds[2].revents & POLLIN) (void)!::read(done_fd_, &drained, sizeof drained);
      {
        std::vector<Done> done;
        {
          const std::lock_guard<std::mutex> lock(queue_mutex_);
          done.swap(done_);
        }
        for (Done& d : done) {
          const auto it = clients.find(d.client);
          if (it == clients.end()) continue;  // gone while its command ran
          Client& c = it->second;
          c.in_flight = false;
          c.last_activity = now;
          ++c.served;
          if (c.out.size() + d.line.size() > options_.max_output) {
            counters_.add(&ServerStatus::slow_dropped);
            c.dead = true;
          } else {
            c.out += d.line;
          }
        }
      }
      if (listening && (fds[0].revents & POLLIN)) accept(now);
      for (std::size_t i = 3; i < fds.size(); ++i) {
        if (fds[i].revents == 0) continue;
        const auto it = clients.find(ids[i - 3]);
        if (it == clients.end()) continue;  // evicted by an accept in this pass
        Client& c = it->second;
        if (fds[i].revents & POLLOUT) flush(c, now);
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) readFrom(c, now);
      }
      for (auto it = clients.begin(); it != clients.end();) {
        Client& c = it->second;
        serve(c, now);
        const bool idle = !c.in_flight && now - c.last_activity > idle_timeout;
        const bool finished = (c.read_closed || c.close_after_flush) && !c.in_flight && c.out.empty() &&
                              (c.close_after_flush || c.in.find('\n') == std::string::npos);
        if (idle && !c.dead && !finished) counters_.add(&ServerStatus::idle_closed);
        if (c.dead || finished || idle) {
          it = closeClient(it);
        } else {
          ++it;
        }
      }
      counters_.set(&ServerStatus::clients, static_cast<int>(clients.size()));
    } catch (const std::exception& e) {
      logError(std::string("server loop: ") + e.what());
    } catch (...) {
      logError("server loop: unknown exception");
    }
  }
  for (auto& [id, c] : clients) ::close(c.fd);
  counters_.set(&ServerStatus::clients, 0);
}

}  // namespace linenav::pipeline
