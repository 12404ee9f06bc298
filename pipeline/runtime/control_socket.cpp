// SPDX-License-Identifier: MIT
// The control socket's server; see control_socket.hpp for what it guarantees.
#include "linenav/pipeline/runtime/control_socket.hpp"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>

#include "linenav/core/clock.hpp"

#ifndef SO_PEERGROUPS
#define SO_PEERGROUPS 59  // Linux 4.13; older headers lack the name
#endif

namespace linenav::pipeline {

namespace {

using namespace std::chrono_literals;
using nlohmann::json;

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

json errorReply(const std::string& what) {
  return {{"ok", false}, {"error", what}};
}

// Bytes a person can read in a log or an error: printable ASCII kept, the rest as \xNN.
std::string printable(std::string_view text, std::size_t limit = 120) {
  std::string out;
  for (const char ch : text.substr(0, limit)) {
    const auto b = static_cast<unsigned char>(ch);
    if (b >= 0x20 && b < 0x7F) {
      out += ch;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", b);
      out += buf;
    }
  }
  if (text.size() > limit) out += "...";
  return out;
}

// nlohmann's message without its "last read: '...'" echo of the raw input.
std::string describeParseError(const json::parse_error& e, const std::string& line) {
  std::string what = e.what();
  if (const auto p = what.find("; last read"); p != std::string::npos) what.resize(p);
  if (const auto p = what.find("] "); p != std::string::npos) what.erase(0, p + 2);
  std::string where = "byte " + std::to_string(e.byte);
  if (e.byte >= 1 && e.byte <= line.size()) {
    char buf[16];
    std::snprintf(buf, sizeof buf, " (0x%02X)", static_cast<unsigned char>(line[e.byte - 1]));
    where += buf;
  }
  return "malformed request at " + where + ": " + printable(what);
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

bool Peer::inGroup(gid_t g) const noexcept {
  return gid == g || std::find(groups.begin(), groups.end(), g) != groups.end();
}

struct ControlServer::Client {
  int fd = -1;
  std::uint64_t id = 0;
  Peer peer;
  std::string in;   // received, not yet a whole line
  std::string out;  // replies not yet taken by the client
  core::Timestamp last_activity{};
  core::Timestamp accepted_at{};
  std::uint64_t served = 0;        // requests answered
  bool in_flight = false;          // a request is with the worker
  bool read_closed = false;        // the client shut down its side
  bool close_after_flush = false;  // answered a fatal error: close once it is sent
  bool dead = false;               // close now
};

ControlServer::ControlServer(std::string path, RequestHandler handler, ControlServerOptions options)
    : path_(std::move(path)), handler_(std::move(handler)), options_(std::move(options)) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path)) {
    throw SocketError("socket path too long (" + std::to_string(path_.size()) + " bytes): " + path_);
  }
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) throw SocketError("cannot create a Unix socket: " + errnoText(errno));
  // A socket file left by a crashed daemon would make bind fail; only remove sockets.
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) ::unlink(path_.c_str());
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const std::string why = errnoText(errno);
    ::close(listen_fd_);
    throw SocketError("cannot bind status socket " + path_ + ": " + why);
  }
  ::chmod(path_.c_str(), options_.mode);
  if (!options_.group.empty()) {
    if (const struct group* g = ::getgrnam(options_.group.c_str())) {
      if (::chown(path_.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0) {
        // Not fatal: the socket still works for its owner.
      }
    }
  }
  // A long backlog: a connecting estop client waits in the kernel queue, not in a retry loop.
  if (::listen(listen_fd_, SOMAXCONN) != 0) {
    const std::string why = errnoText(errno);
    ::close(listen_fd_);
    throw SocketError("cannot listen on " + path_ + ": " + why);
  }
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  done_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  reserve_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  log_refilled_ns_ = core::toNs(core::now());
  worker_ = std::jthread([this](std::stop_token stop) { work(stop); });
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

ControlServer::~ControlServer() {
  worker_.request_stop();
  queue_cv_.notify_all();
  thread_.request_stop();
  const std::uint64_t one = 1;
  if (::write(wake_fd_, &one, sizeof(one)) < 0) {
    // The thread also wakes on its poll timeout.
  }
  if (thread_.joinable()) thread_.join();
  if (worker_.joinable()) worker_.join();
  for (const int fd : {wake_fd_, done_fd_, reserve_fd_, listen_fd_}) {
    if (fd >= 0) ::close(fd);
  }
  ::unlink(path_.c_str());
}

ServerStatus ControlServer::stats() const noexcept {
  ServerStatus s;
  s.present = true;
  s.clients = clients_.load(std::memory_order_relaxed);
  s.accepted = accepted_.load(std::memory_order_relaxed);
  s.requests = requests_.load(std::memory_order_relaxed);
  s.evicted = evicted_.load(std::memory_order_relaxed);
  s.idle_closed = idle_closed_.load(std::memory_order_relaxed);
  s.slow_dropped = slow_dropped_.load(std::memory_order_relaxed);
  s.oversized = oversized_.load(std::memory_order_relaxed);
  s.malformed = malformed_.load(std::memory_order_relaxed);
  s.denied = denied_.load(std::memory_order_relaxed);
  s.busy = busy_.load(std::memory_order_relaxed);
  s.errors = errors_.load(std::memory_order_relaxed);
  s.fd_exhausted = fd_exhausted_.load(std::memory_order_relaxed);
  return s;
}

void ControlServer::logError(const std::string& what) {
  errors_.fetch_add(1, std::memory_order_relaxed);
  const std::lock_guard<std::mutex> lock(log_mutex_);
  if (log_tokens_ < 1.0) {
    ++log_suppressed_;
    return;
  }
  log_tokens_ -= 1.0;
  spdlog::error("control socket {}: {}", path_, printable(what, 300));
}

void ControlServer::logCommand(const Client& c, const std::string& cmd, const json& r) {
  const bool ok = r.is_object() && r.value("ok", false);
  std::string outcome;
  if (ok) {
    outcome = "ok";
    if (r.contains("message") && r["message"].is_string()) outcome += ": " + r["message"].get<std::string>();
  } else {
    outcome = "refused: ";
    outcome += r.is_object() && r.contains("error") && r["error"].is_string() ? r["error"].get<std::string>()
                                                                              : std::string("?");
  }
  const std::string line = "command " + (cmd.empty() ? std::string("(none)") : printable(cmd, 40)) + " from uid " +
                           std::to_string(c.peer.uid) + " pid " + std::to_string(c.peer.pid) + ": " +
                           printable(outcome, 300);
  if (cmd == "status" || cmd == "watch") {
    spdlog::debug("{}", line);
    return;
  }
  // Operator commands are always logged: only operators can send them, one at a time.
  const bool audit = options_.operator_commands.count(cmd) != 0 && ok;
  const std::lock_guard<std::mutex> lock(log_mutex_);
  const std::int64_t now_ns = core::toNs(core::now());
  log_tokens_ = std::min(50.0, log_tokens_ + static_cast<double>(now_ns - log_refilled_ns_) * 5e-9);
  log_refilled_ns_ = now_ns;
  if (!audit && log_tokens_ < 1.0) {
    ++log_suppressed_;
    return;
  }
  if (!audit) log_tokens_ -= 1.0;
  if (log_suppressed_ > 0) {
    spdlog::warn("control socket: {} log lines suppressed by the rate limit", log_suppressed_);
    log_suppressed_ = 0;
  }
  if (ok) {
    spdlog::info("{}", line);
  } else {
    spdlog::warn("{}", line);
  }
}

void ControlServer::reply(Client& c, const json& r, const std::string& cmd, bool log) {
  if (log) logCommand(c, cmd, r);
  ++c.served;
  const std::string line = dumpLine(r);
  if (c.out.size() + line.size() > options_.max_output) {
    // The client does not read its replies: drop it rather than wait for it or buffer more.
    slow_dropped_.fetch_add(1, std::memory_order_relaxed);
    c.dead = true;
    return;
  }
  c.out += line;
}

void ControlServer::onLine(Client& c, const std::string& raw) {
  requests_.fetch_add(1, std::memory_order_relaxed);
  std::string line = raw;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.empty()) return;  // a blank line is a keep-alive, not a request
  json request;
  try {
    request = json::parse(line);
  } catch (const json::parse_error& e) {
    malformed_.fetch_add(1, std::memory_order_relaxed);
    reply(c, errorReply(describeParseError(e, line)), "", true);
    return;
  }
  if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
    malformed_.fetch_add(1, std::memory_order_relaxed);
    reply(c, errorReply("a request is a JSON object with a string \"cmd\""), "", true);
    return;
  }
  const std::string cmd = request["cmd"].get<std::string>();
  const bool is_inline = options_.inline_commands.count(cmd) != 0;
  const bool is_operator_cmd = options_.operator_commands.count(cmd) != 0;
  if (!is_inline && !is_operator_cmd) {
    std::string known;
    for (const auto& set : {options_.inline_commands, options_.operator_commands}) {
      for (const std::string& k : set) known += (known.empty() ? "" : ", ") + k;
    }
    malformed_.fetch_add(1, std::memory_order_relaxed);
    reply(c, errorReply("unknown command '" + printable(cmd, 40) + "' (" + known + ")"), cmd, true);
    return;
  }
  if (is_operator_cmd && options_.is_operator && !options_.is_operator(c.peer)) {
    denied_.fetch_add(1, std::memory_order_relaxed);
    reply(c,
          errorReply("permission denied: '" + cmd + "' needs " + options_.operator_description + "; uid " +
                     std::to_string(c.peer.uid) + " may only use status, watch and estop"),
          cmd, true);
    return;
  }
  if (is_inline) {
    json r;
    try {
      r = handler_(request, c.peer);
    } catch (const std::exception& e) {
      logError(cmd + ": " + e.what());
      r = errorReply(std::string("internal error: ") + e.what());
    }
    reply(c, r, cmd, true);
    return;
  }
  {
    const std::lock_guard<std::mutex> lock(queue_mutex_);
    if (jobs_.size() < options_.max_queued) {
      jobs_.push_back(Job{c.id, std::move(request), c.peer, cmd});
      c.in_flight = true;
    }
  }
  if (c.in_flight) {
    queue_cv_.notify_one();
  } else {
    busy_.fetch_add(1, std::memory_order_relaxed);
    reply(c, errorReply("busy: " + std::to_string(options_.max_queued) + " commands are waiting; try again"), cmd,
          true);
  }
}

void ControlServer::work(std::stop_token stop) {
  while (!stop.stop_requested()) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait_for(lock, 200ms, [&] { return !jobs_.empty() || stop.stop_requested(); });
      if (jobs_.empty()) continue;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    json r;
    try {
      r = handler_(job.request, job.peer);
    } catch (const std::exception& e) {
      logError(job.cmd + ": " + e.what());
      r = errorReply(std::string("internal error: ") + e.what());
    } catch (...) {
      logError(job.cmd + ": unknown exception");
      r = errorReply("internal error");
    }
    Client who;
    who.peer = job.peer;
    logCommand(who, job.cmd, r);
    {
      const std::lock_guard<std::mutex> lock(queue_mutex_);
      done_.push_back(Done{job.client, dumpLine(r)});
    }
    const std::uint64_t one = 1;
    if (::write(done_fd_, &one, sizeof one) < 0) {
      // The I/O thread also looks on its poll timeout.
    }
  }
}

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
      oversized_.fetch_add(1, std::memory_order_relaxed);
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
    evicted_.fetch_add(1, std::memory_order_relaxed);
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
          fd_exhausted_.fetch_add(1, std::memory_order_relaxed);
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
        evicted_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      Client c;
      c.fd = fd;
      c.id = next_id++;
      c.peer = peerOf(fd);
      c.last_activity = now;
      c.accepted_at = now;
      accepted_.fetch_add(1, std::memory_order_relaxed);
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
            slow_dropped_.fetch_add(1, std::memory_order_relaxed);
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
        if (idle && !c.dead && !finished) idle_closed_.fetch_add(1, std::memory_order_relaxed);
        if (c.dead || finished || idle) {
          it = closeClient(it);
        } else {
          ++it;
        }
      }
      clients_.store(static_cast<int>(clients.size()), std::memory_order_relaxed);
    } catch (const std::exception& e) {
      logError(std::string("server loop: ") + e.what());
    } catch (...) {
      logError("server loop: unknown exception");
    }
  }
  for (auto& [id, c] : clients) ::close(c.fd);
  clients_.store(0, std::memory_order_relaxed);
}

}  // namespace linenav::pipeline
