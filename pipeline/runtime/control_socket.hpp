// SPDX-License-Identifier: MIT
// The daemon's status and control socket: a Unix stream socket speaking JSON lines. Each
// request is one JSON object on one line, e.g. {"cmd":"status"}, {"cmd":"estop"},
// {"cmd":"repeat","map":"/var/lib/linenav/maps/hall"} (optionally "route": NAME or "to": KEY,
// and "from": KEY, for a map of several routes); each reply is one JSON object on one
// line with "ok" (true/false) and either the result or "error". The client side is
// control_client.hpp.
//
// What the server guarantees, whatever a client sends or fails to read:
// - It never dies and never blocks: every reply is valid JSON (invalid UTF-8 is replaced,
//   never echoed), every exception in the loop is caught, counted and logged (rate
//   limited), and no write ever waits for a client. Each client has a bounded input line
//   (max_line) and a bounded output buffer (max_output): a longer line is answered with an
//   error and the client closed; a client whose replies pile up unread is dropped.
// - At most max_clients connections: a new one closes one that leaves its replies unread,
//   else the served one idle longest, else the silent one connected longest ago, so a client
//   that has just connected (an estop) is closed last. A client with a request in flight is
//   never closed. A connection idle for idle_timeout is closed. When accept() finds no file
//   descriptor left (EMFILE, ENFILE) a reserved one is freed to accept and close the
//   client at once, and the listening socket rests for 100 ms: no busy loop.
// - Commands in `inline_commands` (status, estop) are answered on the I/O thread as soon as
//   their line is read: their handler must not block. Every other command goes to one worker
//   thread, in order, at most max_queued waiting (more: "busy"); a client has one request in
//   flight at a time. So a slow command (loading a map) never delays an estop.
// - Roles: each connection's SO_PEERCRED (uid, gid, pid) and supplementary groups
//   (SO_PEERGROUPS) are read at accept; a command in `operator_commands` from a peer that
//   is_operator() refuses is answered "permission denied" and never reaches the handler.
//   Every command is logged with the peer's uid and pid and its outcome (status at debug).
#pragma once

#include <nlohmann/json.hpp>
#include <sys/types.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/pipeline/runtime/control_client.hpp"
#include "linenav/pipeline/runtime/server_counters.hpp"
#include "linenav/pipeline/runtime/status.hpp"

namespace linenav::pipeline {

// Who is on the other end of a connection, as the kernel says at connect time.
struct Peer {
  uid_t uid = static_cast<uid_t>(-1);
  gid_t gid = static_cast<gid_t>(-1);
  pid_t pid = 0;
  std::vector<gid_t> groups;  // supplementary groups
  [[nodiscard]] bool inGroup(gid_t g) const noexcept;
};

using RequestHandler = std::function<nlohmann::json(const nlohmann::json& request, const Peer& peer)>;

struct ControlServerOptions {
  unsigned mode = 0660;
  std::string group = "linenav";  // chgrp of the socket file when the group exists
  int max_clients = 32;
  double idle_timeout_s = 10.0;
  std::size_t max_line = 64 * 1024;
  std::size_t max_output = 256 * 1024;
  std::size_t max_queued = 8;
  std::set<std::string> inline_commands = {"status", "watch", "estop"};
  std::set<std::string> operator_commands = {"release", "idle", "teach", "repeat", "resume"};
  // Empty: everyone is an operator.
  std::function<bool(const Peer&)> is_operator;
  // Says who may run operator commands, for the "permission denied" reply.
  std::string operator_description = "an operator";
};

// The protocol's replies: {"ok": true, "message": ...} and {"ok": false, "error": ...}.
[[nodiscard]] nlohmann::json okReply(const std::string& message);
[[nodiscard]] nlohmann::json errorReply(const std::string& error);

class ControlServer {
 public:
  // Binds `path` (removing a stale socket file first), chmod, chgrp. Throws SocketError
  // naming the path on failure.
  ControlServer(std::string path, RequestHandler handler, ControlServerOptions options = {});
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] std::uint64_t requests() const noexcept { return counters_.load().requests; }
  [[nodiscard]] ServerStatus stats() const noexcept;

 private:
  // A connection, owned by the I/O thread.
  struct Client {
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
  // clang-tidy's exception-escape follows nlohmann::json's move constructor into the union
  // value's constructors, which allocate for objects; the library declares it noexcept and it
  // only assigns the moved-from value a null.
  struct Job {  // NOLINT(bugprone-exception-escape)
    std::uint64_t client = 0;
    nlohmann::json request;
    Peer peer;
    std::string cmd;
  };
  struct Done {
    std::uint64_t client = 0;
    std::string line;
  };

  void run(std::stop_token stop);
  void work(std::stop_token stop);
  void onLine(Client& c, const std::string& line);
  void reply(Client& c, const nlohmann::json& reply, const std::string& cmd, bool log);
  void logCommand(const Client& c, const std::string& cmd, const nlohmann::json& reply);
  void logError(const std::string& what);

  std::string path_;
  RequestHandler handler_;
  ControlServerOptions options_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;     // ends poll() at shutdown
  int done_fd_ = -1;     // the worker has replies
  int reserve_fd_ = -1;  // kept free for EMFILE

  std::mutex queue_mutex_;  // jobs_ and done_ only; held for a push or a swap, never longer
  std::condition_variable queue_cv_;
  std::deque<Job> jobs_;
  std::vector<Done> done_;

  // Written by the I/O thread; errors_ by both threads (logError).
  ServerCounters<ServerStatus> counters_;
  std::atomic<std::uint64_t> errors_{0};

  // Log rate limit (I/O thread and worker): a burst, then a few lines a second.
  std::mutex log_mutex_;
  double log_tokens_ = 50.0;
  std::int64_t log_refilled_ns_ = 0;
  std::uint64_t log_suppressed_ = 0;

  std::jthread worker_;
  std::jthread thread_;
};

}  // namespace linenav::pipeline
