// SPDX-License-Identifier: MIT
// Hostile and careless clients against the real linenavd on the simulated bench (issue 16,
// point 8): bytes that are not requests, floods of connections, clients that never read or
// never speak, viewers asking for operator commands, paths outside the configured roots.
// Each test starts its own daemon process (daemon_process.hpp) and asserts on what it
// measures: the replies, the daemon's file descriptors, memory and CPU time from /proc, and
// the time an estop takes to reach the simulated robot. Each TEST is its own ctest entry;
// they run in parallel.
#include <grp.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <numeric>

#include "security_support.hpp"

namespace linenav::security {
namespace {

using namespace std::chrono_literals;

// One byte of invalid UTF-8 used to abort the daemon (the error reply echoed it and its
// serialization threw outside the try block).
TEST(Security, InvalidUtf8GetsAValidJsonErrorNamingTheByteAndTheDaemonLives) {
  DaemonProcess d("utf8");
  const std::vector<std::string> hostile = {
      "\xff\n",
      "{\"cmd\":\"\xff\xfe\"}\n",
      "{\"cmd\":\"status\",\"x\":\"\xc3\x28\"}\n",        // a lead byte without its continuation
      "{\"cmd\":\"\xc0\xaf\"}\n",                         // an overlong encoding of '/'
      "{\"cmd\":\"repeat\",\"map\":\"\xed\xa0\x80\"}\n",  // a UTF-16 surrogate in UTF-8
      "{\"cmd\":\"\\ud800\"}\n",                          // a lone surrogate as a JSON escape
      "\x01\x02\x03\x80\n",
  };
  RawClient c(d.socket);
  for (const std::string& h : hostile) ASSERT_TRUE(c.sendAll(h));
  const std::vector<std::string> replies = c.readLines(hostile.size());
  ASSERT_EQ(replies.size(), hostile.size()) << d.log();
  for (std::size_t i = 0; i < replies.size(); ++i) {
    const json r = json::parse(replies[i]);  // throws (fails the test) unless valid JSON and UTF-8
    EXPECT_FALSE(r.at("ok").get<bool>()) << replies[i];
    EXPECT_EQ(replies[i].find('\xff'), std::string::npos);
    std::printf("[security] %s\n", replies[i].c_str());
  }
  EXPECT_NE(json::parse(replies[0]).at("error").get<std::string>().find("byte 1 (0xFF)"), std::string::npos);
  ASSERT_TRUE(d.alive()) << d.log();
  const json s = d.status();
  EXPECT_GE(s.at("server").at("malformed").get<int>(), 6);
  EXPECT_EQ(s.at("server").at("errors").get<int>(), 0) << "an exception reached the server loop";
  EXPECT_EQ(s.at("mode"), "idle");
}

TEST(Security, TenMegabytesWithoutNewlineAreRefusedAndTheDaemonMemoryStaysBounded) {
  DaemonProcess d("10mb");
  const long rss0 = d.rssKb();
  RawClient c(d.socket);
  const std::string chunk(64 * 1024, 'a');
  std::size_t sent = 0;
  const Clock::time_point t0 = Clock::now();
  while (sent < 10u * 1024 * 1024 && secondsSince(t0) < 10.0) {
    const ssize_t n = c.sendSome(chunk);
    if (n < 0) break;  // the daemon closed the connection
    sent += static_cast<std::size_t>(n);
    if (n == 0) std::this_thread::sleep_for(1ms);
  }
  const std::vector<std::string> replies = c.readLines(1, 2.0);
  const long rss1 = d.rssKb();
  std::printf("[security] 10 MB line: %zu bytes taken before the daemon closed; RSS %ld -> %ld kB\n", sent, rss0, rss1);
  ASSERT_EQ(replies.size(), 1U);
  EXPECT_NE(json::parse(replies[0]).at("error").get<std::string>().find("longer than 65536 bytes"), std::string::npos);
  EXPECT_LT(sent, 10u * 1024 * 1024) << "the daemon kept reading a line it had refused";
  EXPECT_LT(rss1 - rss0, 8 * 1024) << "the daemon buffered the line";
  ASSERT_TRUE(d.alive());
  EXPECT_EQ(d.status().at("server").at("oversized").get<int>(), 1);
}

// A thousand connections held open: the client cap closes the oldest idle ones, so the
// daemon's descriptors stay bounded, its loop does not spin, and an estop still gets in.
TEST(Security, AThousandConnectionsNeitherExhaustTheDaemonNorSpinItNorBlockEstop) {
  raiseFileLimit();
  DaemonOptions o;
  o.realtime = true;  // the robot port's thread as shipped: E_STOP goes out whatever the load
  DaemonProcess d("1000", o);
  const std::vector<EstopTiming> quiet = quietEstops(d);
  const int fds0 = d.fdCount();
  std::vector<std::unique_ptr<RawClient>> held;
  for (int i = 0; i < 1000; ++i) held.push_back(std::make_unique<RawClient>(d.socket, true));
  std::this_thread::sleep_for(500ms);
  const int fds1 = d.fdCount();
  const double cpu0 = d.cpuSeconds();
  std::this_thread::sleep_for(2s);
  const double cpu_s = d.cpuSeconds() - cpu0;
  std::vector<EstopTiming> runs;
  for (int i = 0; i < 5; ++i) runs.push_back(timedEstop(d));
  report("1000 connections held", runs);
  const json s = d.status();
  std::printf("[security] 1000 connections: daemon fds %d -> %d, CPU %.3f s over 2 s held, evicted %d\n", fds0, fds1,
              cpu_s, s.at("server").at("evicted").get<int>());
  EXPECT_LE(fds1 - fds0, 32 + 2);
  EXPECT_LT(cpu_s, 0.2) << "the loop spins";
  EXPECT_GE(s.at("server").at("evicted").get<int>(), 1000 - 32);
  expectFastEstops(runs, quiet);
  EXPECT_TRUE(s.at("estop").get<bool>());
}

// Out of file descriptors (RLIMIT_NOFILE 64 below a cap of 200 clients): accept() fails with
// EMFILE; the daemon closes its idle clients for room or rests its listening socket, never
// spins, and serves again once the flood ends.
TEST(Security, RunningOutOfFileDescriptorsDoesNotSpinTheDaemon) {
  raiseFileLimit();
  DaemonOptions o;
  o.nofile = 64;
  o.extra_status = "max_clients: 200";
  DaemonProcess d("emfile", o);
  std::vector<std::unique_ptr<RawClient>> held;
  for (int i = 0; i < 300; ++i) held.push_back(std::make_unique<RawClient>(d.socket, true));
  std::this_thread::sleep_for(500ms);
  const double cpu0 = d.cpuSeconds();
  std::this_thread::sleep_for(2s);
  const double cpu_s = d.cpuSeconds() - cpu0;
  const EstopTiming t = timedEstop(d);
  held.clear();
  std::this_thread::sleep_for(300ms);
  const json s = d.status();
  std::printf("[security] EMFILE: fd_exhausted %d, CPU %.3f s over 2 s, estop during it: code %d, %.1f ms\n",
              s.at("server").at("fd_exhausted").get<int>(), cpu_s, t.code, t.request_ms);
  EXPECT_GE(s.at("server").at("fd_exhausted").get<int>(), 1);
  EXPECT_LT(cpu_s, 0.2) << "the loop spins on EMFILE";
  EXPECT_EQ(t.code, 0) << "the estop did not get a descriptor";
  EXPECT_TRUE(s.at("estop").get<bool>());
  ASSERT_TRUE(d.alive());
}

// Fifty clients that pipeline status requests and never read a reply (each dropped when its
// output buffer fills, and reconnecting), while linenavctl estop is timed.
TEST(Security, FiftyClientsThatNeverReadDoNotDelayEstop) {
  raiseFileLimit();
  DaemonOptions o;
  o.realtime = true;  // the robot port's thread as shipped: E_STOP goes out whatever the load
  DaemonProcess d("noread", o);
  const std::vector<EstopTiming> quiet = quietEstops(d);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> reconnects{0};
  std::vector<std::thread> hostile;
  const Joiner joiner{stop, hostile};
  for (int i = 0; i < 50; ++i) {
    hostile.emplace_back([&] {
      std::string burst;
      for (int k = 0; k < 64; ++k) burst += "{\"cmd\":\"status\"}\n";
      while (!stop) {
        try {
          RawClient c(d.socket, true);
          while (!stop) {
            const ssize_t n = c.sendSome(burst);
            if (n < 0) break;  // dropped: connect again
            std::this_thread::sleep_for(2ms);
          }
          ++reconnects;
          // Back within 20 ms: fifty clients always there, without a connect loop that
          // takes the whole (shared) machine, the simulated robots of parallel tests included.
          std::this_thread::sleep_for(20ms);
        } catch (const std::exception&) {
          std::this_thread::sleep_for(5ms);
        }
      }
    });
  }
  std::this_thread::sleep_for(1s);
  std::vector<EstopTiming> runs;
  for (int i = 0; i < 10; ++i) {
    runs.push_back(timedEstop(d));
    std::this_thread::sleep_for(100ms);
  }
  stop = true;
  for (std::thread& t : hostile) t.join();
  report("50 clients that never read", runs);
  const json s = d.status();
  std::printf("[security] never-reading clients: dropped %d, evicted %d, requests %d, reconnects %llu\n",
              s.at("server").at("slow_dropped").get<int>(), s.at("server").at("evicted").get<int>(),
              s.at("server").at("requests").get<int>(), static_cast<unsigned long long>(reconnects.load()));
  EXPECT_GE(s.at("server").at("slow_dropped").get<int>() + s.at("server").at("evicted").get<int>(), 50);
  expectFastEstops(runs, quiet);
  EXPECT_TRUE(s.at("estop").get<bool>());
  EXPECT_EQ(s.at("estop_reason"), "operator_request");
  ASSERT_TRUE(d.alive());
}

// A client that connects and sends nothing is closed after status.idle_timeout_s; the cap
// full of them still lets an estop in.
TEST(Security, ASilentClientIsClosedAfterTheIdleTimeoutAndSilentClientsDoNotKeepEstopOut) {
  DaemonOptions o;
  o.extra_status = "idle_timeout_s: 1.0";
  o.realtime = true;
  DaemonProcess d("silent", o);
  const std::vector<EstopTiming> quiet = quietEstops(d);
  double closed_after = -1.0;
  {
    RawClient one(d.socket);
    closed_after = one.secondsUntilClosed(5.0);
  }
  std::vector<std::unique_ptr<RawClient>> cap;
  for (int i = 0; i < 40; ++i) cap.push_back(std::make_unique<RawClient>(d.socket, true));
  std::this_thread::sleep_for(200ms);
  std::vector<EstopTiming> runs;
  for (int i = 0; i < 5; ++i) runs.push_back(timedEstop(d));
  report("the cap full of silent clients", runs);
  const bool drained = waitFor([&] { return d.status().at("server").at("clients").get<int>() <= 1; }, 3.0);
  const json s = d.status();
  std::printf("[security] silent client: closed after %.2f s (idle_timeout_s 1.0); then idle_closed %d, evicted %d\n",
              closed_after, s.at("server").at("idle_closed").get<int>(), s.at("server").at("evicted").get<int>());
  EXPECT_GE(closed_after, 0.95);
  EXPECT_LE(closed_after, 1.0 + 0.6);
  expectFastEstops(runs, quiet);
  EXPECT_GE(s.at("server").at("evicted").get<int>(), 40 - 32);
  // The rest of the silent clients are closed by the idle timeout, and counted.
  EXPECT_TRUE(drained);
  EXPECT_GE(s.at("server").at("idle_closed").get<int>(), 1 + 20);
}

// Viewers may look and stop, not release or drive: the operator set excludes the test's own
// uid here (and, when run as root, a client of another uid is tried too).
TEST(Security, AViewerIsRefusedReleaseButMayStopTheRobot) {
  DaemonOptions o;
  o.access = "{operator_user: \"\", operator_group: \"\", owner_is_operator: false}";
  DaemonProcess d("viewer", o);
  const ProcessRun estop = d.ctl({"estop"});
  const ProcessRun release = d.ctl({"release"});
  const ProcessRun teach = d.ctl({"teach", (d.dir / "rec").string()});
  const ProcessRun status = d.ctl({"status", "--json"});
  std::printf("[security] viewer: estop %d, release %d (%s), teach %d, status %d\n", estop.code, release.code,
              release.err.c_str(), teach.code, status.code);
  EXPECT_EQ(estop.code, 0) << estop.err;
  EXPECT_EQ(release.code, 1);
  EXPECT_NE(release.err.find("permission denied"), std::string::npos) << release.err;
  EXPECT_NE(teach.code, 0);
  EXPECT_EQ(status.code, 0);
  const json s = d.status();
  EXPECT_TRUE(s.at("estop").get<bool>()) << "a viewer's release cleared the latch";
  EXPECT_EQ(s.at("server").at("denied").get<int>(), 2);
  const std::string log = d.log();
  EXPECT_NE(log.find("command release from uid " + std::to_string(::getuid()) + " pid "), std::string::npos) << log;
  EXPECT_NE(log.find("refused: permission denied"), std::string::npos) << log;
  if (::geteuid() == 0) {
    // A real other user (nobody) against a daemon whose operators are root and its group.
    // linenavctl runs from a copy in the daemon's directory: the build tree may not be
    // reachable for nobody.
    DaemonProcess d2("viewer-root", {});
    const fs::path ctl = d2.dir / "linenavctl";
    fs::copy_file(LINENAVCTL, ctl);
    fs::permissions(ctl, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                             fs::perms::others_exec);
    fs::permissions(d2.dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                fs::perms::others_read | fs::perms::others_exec);
    const auto as_nobody = [] {
      if (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(99);
    };
    const ProcessRun other = runProgram({ctl.string(), "--socket", d2.socket, "release"}, 20.0, as_nobody);
    const ProcessRun other_estop = runProgram({ctl.string(), "--socket", d2.socket, "estop"}, 20.0, as_nobody);
    std::printf("[security] uid 65534: release %d (%s), estop %d\n", other.code, other.err.c_str(), other_estop.code);
    EXPECT_EQ(other.code, 1);
    EXPECT_NE(other.err.find("permission denied"), std::string::npos) << other.err;
    EXPECT_EQ(other_estop.code, 0) << other_estop.err;
    EXPECT_NE(d2.log().find("from uid 65534"), std::string::npos);
  }
}

// Paths: the daemon refuses anything outside its roots, also through a symbolic link, and a
// relative path it is sent; linenavctl resolves relative ones against its working directory.
TEST(Security, TeachAndRepeatPathsAreConfinedToTheConfiguredRoots) {
  DaemonProcess d("paths");
  fs::create_symlink("/etc", d.dir / "escape");
  const ProcessRun outside = d.ctl({"teach", "/etc/linenav-rec"});
  const ProcessRun via_link = d.ctl({"repeat", (d.dir / "escape").string()});
  const ProcessRun raw = [&] {
    ProcessRun r;
    const json reply = d.request({{"cmd", "teach"}, {"dir", "relative/rec"}});
    r.code = reply.at("ok").get<bool>() ? 0 : 1;
    r.err = reply.value("error", "");
    return r;
  }();
  std::printf("[security] paths: %s | %s | %s\n", outside.err.c_str(), via_link.err.c_str(), raw.err.c_str());
  EXPECT_NE(outside.code, 0);
  EXPECT_NE(outside.err.find("outside the directories"), std::string::npos) << outside.err;
  EXPECT_NE(via_link.code, 0);
  EXPECT_NE(via_link.err.find("outside the directories"), std::string::npos) << via_link.err;
  EXPECT_NE(raw.err.find("not an absolute path"), std::string::npos) << raw.err;
  EXPECT_EQ(d.status().at("mode"), "idle");
  EXPECT_FALSE(fs::exists("/etc/linenav-rec"));
  // A relative path from linenavctl's working directory, inside the roots: the daemon gets
  // it absolute. Teaching moves the robot, so the armed marker is in state.dir while it
  // runs, and a clean stop (idle) removes it.
  const std::string dir = d.dir.string();
  const ProcessRun relative = d.ctl({"teach", "rec"}, [&dir] {
    if (::chdir(dir.c_str()) != 0) ::_exit(98);
  });
  const json teaching = d.status();
  const bool armed_while_teaching = fs::exists(d.dir / "state" / "armed.json");
  const ProcessRun idle = d.ctl({"idle"});
  const json after = d.status();
  std::printf(
      "[security] relative path: teach rec from %s -> %s (mode %s); armed.json while teaching %s, after idle %s\n",
      dir.c_str(), teaching.at("recording").get<std::string>().c_str(), teaching.at("mode").get<std::string>().c_str(),
      armed_while_teaching ? "present" : "absent", fs::exists(d.dir / "state" / "armed.json") ? "present" : "absent");
  EXPECT_EQ(relative.code, 0) << relative.err;
  EXPECT_EQ(teaching.at("mode"), "teach");
  EXPECT_EQ(teaching.at("recording"), (fs::canonical(d.dir) / "rec").string());
  EXPECT_TRUE(teaching.at("armed").get<bool>());
  EXPECT_TRUE(armed_while_teaching);
  EXPECT_EQ(idle.code, 0) << idle.err;
  EXPECT_EQ(after.at("mode"), "idle");
  EXPECT_FALSE(after.at("armed").get<bool>());
  EXPECT_FALSE(fs::exists(d.dir / "state" / "armed.json"));
  EXPECT_TRUE(fs::exists(d.dir / "rec"));
}

}  // namespace
}  // namespace linenav::security
