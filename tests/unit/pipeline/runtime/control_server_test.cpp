// SPDX-License-Identifier: MIT
// The control server against careless and hostile clients, in-process: replies are valid
// JSON whatever arrives, an exception in a handler is an error reply (counted), a client
// that does not read is dropped rather than waited for, the cap closes the client idle
// longest, idle clients are closed, viewers never reach the handler with an operator
// command, and a slow operator command does not delay an estop.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>

#include "linenav/pipeline/runtime/control_socket.hpp"

namespace linenav::pipeline {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::string tempSocket(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string(name) + "-" + std::to_string(::getpid()) + ".sock"))
      .string();
}

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

int connectTo(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void writeAll(int fd, const std::string& s) {
  ASSERT_EQ(::write(fd, s.data(), s.size()), static_cast<ssize_t>(s.size()));
}

// Reads one line (or "" when the peer closed or the timeout passed).
std::string readLine(int fd, double timeout_s = 2.0) {
  std::string line;
  const Clock::time_point t0 = Clock::now();
  while (since(t0) < timeout_s) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char c;
    const ssize_t n = ::recv(fd, &c, 1, 0);
    if (n <= 0) return line;
    if (c == '\n') return line;
    line += c;
  }
  return line;
}

// True when the peer closed within the timeout (after any pending lines).
bool closedWithin(int fd, double timeout_s) {
  const Clock::time_point t0 = Clock::now();
  while (since(t0) < timeout_s) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN)) return true;
  }
  return false;
}

json echo(const json& req, const Peer& peer) {
  return {{"ok", true}, {"cmd", req["cmd"]}, {"uid", peer.uid}, {"pid", peer.pid}};
}

TEST(ControlServer, EveryReplyIsValidJsonWhateverTheBytes) {
  const std::string path = tempSocket("ln-cs-utf8");
  ControlServer server(path, echo);
  const int fd = connectTo(path);
  ASSERT_GE(fd, 0);
  const std::vector<std::string> lines = {"\xff",
                                          "{\"cmd\":\"\xff\"}",
                                          "{\"cmd\":\"status\",\"a\":\"\xe2\x82\"}",
                                          "[\"\xc0\x80\"]",
                                          std::string("{\"cmd\":\"st\0atus\"}", 17),
                                          "\x7f\x01"};
  for (const std::string& l : lines) writeAll(fd, l + "\n");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string reply = readLine(fd);
    ASSERT_FALSE(reply.empty()) << "no reply to line " << i;
    const json r = json::parse(reply);
    EXPECT_FALSE(r["ok"].get<bool>()) << reply;
  }
  EXPECT_EQ(server.stats().malformed, lines.size());
  EXPECT_EQ(server.stats().errors, 0U);
  ::close(fd);
  EXPECT_TRUE(requestOnce(path, {{"cmd", "status"}})["ok"].get<bool>());
}

TEST(ControlServer, AHandlerExceptionIsAnErrorReplyCountedOnce) {
  const std::string path = tempSocket("ln-cs-throw");
  ControlServer server(path, [](const json& req, const Peer&) -> json {
    if (req["cmd"] == "estop") throw std::runtime_error("boom");
    return {{"ok", true}};
  });
  const json r = requestOnce(path, {{"cmd", "estop"}});
  EXPECT_FALSE(r["ok"].get<bool>());
  EXPECT_EQ(r["error"], "internal error: boom");
  EXPECT_EQ(server.stats().errors, 1U);
  EXPECT_TRUE(requestOnce(path, {{"cmd", "status"}})["ok"].get<bool>());
}

TEST(ControlServer, PeerCredentialsAreTheConnectingProcesses) {
  const std::string path = tempSocket("ln-cs-cred");
  ControlServer server(path, echo);
  const json r = requestOnce(path, {{"cmd", "status"}});
  EXPECT_EQ(r["uid"].get<long>(), static_cast<long>(::getuid()));
  EXPECT_EQ(r["pid"].get<long>(), static_cast<long>(::getpid()));
}

// A client that pipelines requests and never reads fills its output buffer and is dropped;
// meanwhile another client's estop is answered.
TEST(ControlServer, AClientThatDoesNotReadIsDroppedAndOthersAreServed) {
  const std::string path = tempSocket("ln-cs-noread");
  ControlServerOptions o;
  o.max_output = 64 * 1024;
  ControlServer server(
      path,
      [](const json& req, const Peer&) -> json {
        return {{"ok", true}, {"pad", std::string(req["cmd"] == "status" ? 8000 : 1, 'x')}};
      },
      o);
  const int hog = connectTo(path);
  ASSERT_GE(hog, 0);
  ::fcntl(hog, F_SETFL, O_NONBLOCK);
  std::string burst;
  for (int i = 0; i < 50; ++i) burst += "{\"cmd\":\"status\"}\n";
  const Clock::time_point t0 = Clock::now();
  while (server.stats().slow_dropped == 0 && since(t0) < 5.0) {
    (void)::send(hog, burst.data(), burst.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    std::this_thread::sleep_for(1ms);
  }
  const double dropped_after = since(t0);
  const Clock::time_point t1 = Clock::now();
  const json r = requestOnce(path, {{"cmd", "estop"}});
  std::printf("[control] a client that does not read: dropped after %.3f s; an estop meanwhile %.2f ms\n",
              dropped_after, since(t1) * 1e3);
  EXPECT_EQ(server.stats().slow_dropped, 1U);
  EXPECT_TRUE(r["ok"].get<bool>());
  EXPECT_TRUE(closedWithin(hog, 2.0));
  ::close(hog);
}

TEST(ControlServer, TheCapClosesTheClientIdleLongest) {
  const std::string path = tempSocket("ln-cs-cap");
  ControlServerOptions o;
  o.max_clients = 3;
  ControlServer server(path, echo, o);
  const int a = connectTo(path);
  std::this_thread::sleep_for(20ms);
  const int b = connectTo(path);
  std::this_thread::sleep_for(20ms);
  const int c = connectTo(path);
  std::this_thread::sleep_for(600ms);     // none of them fresh any more
  writeAll(a, "{\"cmd\":\"status\"}\n");  // a was first, but now it is the most recent
  ASSERT_FALSE(readLine(a).empty());
  const int d = connectTo(path);
  EXPECT_NE(readLine(b).find("closed to make room"), std::string::npos);
  EXPECT_TRUE(closedWithin(b, 1.0));
  writeAll(d, "{\"cmd\":\"status\"}\n");
  EXPECT_FALSE(readLine(d).empty());
  writeAll(a, "{\"cmd\":\"status\"}\n");
  EXPECT_FALSE(readLine(a).empty());
  EXPECT_EQ(server.stats().evicted, 1U);
  EXPECT_EQ(server.stats().clients, 3);
  for (const int fd : {a, b, c, d}) ::close(fd);
}

// A client that has just connected and not sent its line yet is closed last, even when the
// others are all more recently active.
TEST(ControlServer, AFreshlyConnectedClientIsClosedLast) {
  const std::string path = tempSocket("ln-cs-fresh");
  ControlServerOptions o;
  o.max_clients = 3;
  ControlServer server(path, echo, o);
  const int fresh = connectTo(path);
  const int a = connectTo(path);
  const int b = connectTo(path);
  for (const int fd : {a, b}) {
    writeAll(fd, "{\"cmd\":\"status\"}\n");
    ASSERT_FALSE(readLine(fd).empty());
  }
  const int d = connectTo(path);
  writeAll(fresh, "{\"cmd\":\"estop\"}\n");
  EXPECT_EQ(json::parse(readLine(fresh))["cmd"], "estop");
  EXPECT_NE(readLine(a).find("closed to make room"), std::string::npos);
  for (const int fd : {fresh, a, b, d}) ::close(fd);
}

TEST(ControlServer, AnIdleClientIsClosedAfterTheTimeout) {
  const std::string path = tempSocket("ln-cs-idle");
  ControlServerOptions o;
  o.idle_timeout_s = 0.3;
  ControlServer server(path, echo, o);
  const int fd = connectTo(path);
  const Clock::time_point t0 = Clock::now();
  EXPECT_TRUE(closedWithin(fd, 3.0));
  const double after = since(t0);
  std::printf("[control] idle client closed after %.3f s (idle_timeout_s 0.3)\n", after);
  EXPECT_GE(after, 0.28);
  EXPECT_EQ(server.stats().idle_closed, 1U);
  ::close(fd);
}

TEST(ControlServer, AViewersOperatorCommandNeverReachesTheHandler) {
  const std::string path = tempSocket("ln-cs-role");
  std::atomic<int> handled{0};
  ControlServerOptions o;
  o.is_operator = [](const Peer&) { return false; };
  o.operator_description = "uid 0 or the group linenav";
  ControlServer server(
      path,
      [&](const json& req, const Peer& p) {
        ++handled;
        return echo(req, p);
      },
      o);
  const json r = requestOnce(path, {{"cmd", "release"}});
  EXPECT_FALSE(r["ok"].get<bool>());
  EXPECT_EQ(r["error"].get<std::string>().rfind("permission denied: 'release' needs uid 0 or the group linenav", 0), 0U)
      << r["error"];
  EXPECT_EQ(handled.load(), 0);
  EXPECT_TRUE(requestOnce(path, {{"cmd", "estop"}})["ok"].get<bool>());
  EXPECT_EQ(handled.load(), 1);
  EXPECT_EQ(server.stats().denied, 1U);
}

// An operator command that takes seconds (loading a map) runs on the worker: an estop from
// another client is answered meanwhile, and the slow one gets its reply afterwards.
TEST(ControlServer, ASlowOperatorCommandDoesNotDelayAnEstop) {
  const std::string path = tempSocket("ln-cs-slow");
  ControlServer server(path, [](const json& req, const Peer& p) {
    if (req["cmd"] == "repeat") std::this_thread::sleep_for(1500ms);
    return echo(req, p);
  });
  const int slow = connectTo(path);
  writeAll(slow, "{\"cmd\":\"repeat\",\"map\":\"/m\"}\n");
  std::this_thread::sleep_for(100ms);
  const Clock::time_point t0 = Clock::now();
  const json r = requestOnce(path, {{"cmd", "estop"}});
  const double estop_s = since(t0);
  std::printf("[control] estop while a 1.5 s operator command runs: %.2f ms\n", estop_s * 1e3);
  EXPECT_TRUE(r["ok"].get<bool>());
  EXPECT_LT(estop_s, 1.0);
  const std::string late = readLine(slow, 3.0);
  EXPECT_EQ(json::parse(late)["cmd"], "repeat");
  ::close(slow);
}

TEST(ControlServer, AFullWorkerQueueAnswersBusy) {
  const std::string path = tempSocket("ln-cs-busy");
  ControlServerOptions o;
  o.max_queued = 1;
  ControlServer server(
      path,
      [](const json& req, const Peer& p) {
        std::this_thread::sleep_for(400ms);
        return echo(req, p);
      },
      o);
  std::vector<int> fds;
  for (int i = 0; i < 3; ++i) {
    fds.push_back(connectTo(path));
    writeAll(fds.back(), "{\"cmd\":\"idle\"}\n");
    std::this_thread::sleep_for(30ms);
  }
  int busy = 0;
  for (const int fd : fds) {
    const std::string line = readLine(fd, 3.0);
    if (line.find("busy") != std::string::npos) ++busy;
    ::close(fd);
  }
  EXPECT_EQ(busy, 1);  // one running, one queued, one refused
  EXPECT_EQ(server.stats().busy, 1U);
}

TEST(ControlServer, ALineLongerThanTheLimitIsAnsweredAndTheClientClosed) {
  const std::string path = tempSocket("ln-cs-long");
  ControlServerOptions o;
  o.max_line = 1024;
  ControlServer server(path, echo, o);
  const int fd = connectTo(path);
  const std::string big(4096, 'x');
  (void)::send(fd, big.data(), big.size(), MSG_NOSIGNAL);
  const std::string reply = readLine(fd);
  EXPECT_NE(reply.find("longer than 1024 bytes"), std::string::npos) << reply;
  EXPECT_TRUE(closedWithin(fd, 1.0));
  EXPECT_EQ(server.stats().oversized, 1U);
  ::close(fd);
}

}  // namespace
}  // namespace linenav::pipeline
