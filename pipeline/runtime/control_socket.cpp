// SPDX-License-Identifier: MIT
// The control socket's server: its socket, the requests and replies, the worker and the
// command log; see control_socket.hpp for what it guarantees. The I/O thread's loop (accept,
// read, write, the client cap) is control_socket_loop.cpp.
#include "linenav/pipeline/runtime/control_socket.hpp"

#include <fcntl.h>
#include <grp.h>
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

#include "linenav/core/clock.hpp"

namespace linenav::pipeline {

namespace {

using namespace std::chrono_literals;
using nlohmann::json;

std::string errnoText(int err) {
  return std::strerror(err);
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

}  // namespace

json okReply(const std::string& message) {
  return {{"ok", true}, {"message", message}};
}

json errorReply(const std::string& error) {
  return {{"ok", false}, {"error", error}};
}

bool Peer::inGroup(gid_t g) const noexcept {
  return gid == g || std::find(groups.begin(), groups.end(), g) != groups.end();
}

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
  ServerStatus s = counters_.load();
  s.present = true;
  s.errors = errors_.load(std::memory_order_relaxed);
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
    counters_.add(&ServerStatus::slow_dropped);
    c.dead = true;
    return;
  }
  c.out += line;
}

void ControlServer::onLine(Client& c, const std::string& raw) {
  counters_.add(&ServerStatus::requests);
  std::string line = raw;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.empty()) return;  // a blank line is a keep-alive, not a request
  json request;
  try {
    request = json::parse(line);
  } catch (const json::parse_error& e) {
    counters_.add(&ServerStatus::malformed);
    reply(c, errorReply(describeParseError(e, line)), "", true);
    return;
  }
  if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
    counters_.add(&ServerStatus::malformed);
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
    counters_.add(&ServerStatus::malformed);
    reply(c, errorReply("unknown command '" + printable(cmd, 40) + "' (" + known + ")"), cmd, true);
    return;
  }
  if (is_operator_cmd && options_.is_operator && !options_.is_operator(c.peer)) {
    counters_.add(&ServerStatus::denied);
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
    counters_.add(&ServerStatus::busy);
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

}  // namespace linenav::pipeline
