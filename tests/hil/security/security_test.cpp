// SPDX-License-Identifier: MIT
// Hostile and careless clients against the real linenavd on the simulated bench (issue 16,
// point 8). Each test starts its own daemon process (daemon_process.hpp) and asserts on
// what it measures: the replies, the daemon's file descriptors, memory and CPU time from
// /proc, and what the simulated robot's wheels did (its ground truth, the simulator's side
// of the serial line). Each TEST is its own ctest entry; they run in parallel.
#include <fcntl.h>
#include <grp.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <numeric>

#include "daemon_process.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::security {
namespace {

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
EstopTiming timedEstop(const DaemonProcess& d) {
  EstopTiming t;
  const double start = monotonicSeconds();
  const ProcessRun r = d.ctl({"--timing", "estop"});
  t.code = r.code;
  t.wall_ms = r.wall_ms;
  if (const auto p = r.err.find("total "); p != std::string::npos) t.request_ms = std::stod(r.err.substr(p + 6));
  const bool seen = waitFor(
      [&] {
        const double at = d.status().at("sim").at("last_estop_s").get<double>();
        if (at < start) return false;
        t.robot_ms = (at - start) * 1000.0;
        return true;
      },
      2.0, 5);
  if (!seen) {
    const json s = d.status();
    t.note = "linenavctl: " + r.err + "; robot " + s.at("robot").dump() + "; sim " + s.at("sim").dump();
  }
  return t;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? -1.0 : v[v.size() / 2];
}

// The target is 50 ms (issue 16) on an otherwise quiet machine. The suite runs on shared
// 2-core machines whose load can reach 30, where a process that is only woken needs tens of
// milliseconds to get a CPU. So each test first times estop with no hostile client
// (`quiet`, then released) and holds the median under hostile load to the quiet median plus
// the 50 ms: a server that blocks behind its clients is slow on every call, while the
// machine's own slowness is in both. Each call only has to stay under 250 ms more than the
// slowest quiet one (the old server took 1-20 s under the same loads). Both sets of figures
// are printed.
constexpr double kEstopTargetMs = 50.0;
constexpr double kEstopEachMs = 250.0;

void expectFastEstops(const std::vector<EstopTiming>& runs, const std::vector<EstopTiming>& quiet) {
  std::vector<double> request;
  std::vector<double> quiet_request;
  for (const EstopTiming& t : quiet) quiet_request.push_back(t.request_ms);
  const double quiet_max = *std::max_element(quiet_request.begin(), quiet_request.end());
  for (const EstopTiming& t : runs) {
    EXPECT_EQ(t.code, 0);
    EXPECT_GE(t.robot_ms, 0.0) << "no E_STOP reached the robot within 2 s: " << t.note;
    EXPECT_LE(t.request_ms, quiet_max + kEstopEachMs);
    request.push_back(t.request_ms);
  }
  EXPECT_LE(median(request), median(quiet_request) + kEstopTargetMs);
}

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

void report(const char* what, const std::vector<EstopTiming>& runs) {
  std::vector<double> request;
  std::vector<double> wall;
  std::vector<double> robot;
  for (const EstopTiming& t : runs) {
    request.push_back(t.request_ms);
    wall.push_back(t.wall_ms);
    robot.push_back(t.robot_ms);
  }
  std::printf(
      "[security] %s: %zu x linenavctl estop: request median %.1f max %.1f ms | process median %.1f max %.1f ms"
      " | to E_STOP at the robot median %.1f max %.1f ms\n",
      what, runs.size(), median(request), *std::max_element(request.begin(), request.end()), median(wall),
      *std::max_element(wall.begin(), wall.end()), median(robot), *std::max_element(robot.begin(), robot.end()));
  ::testing::Test::RecordProperty("estop_request_max_ms",
                                  std::to_string(*std::max_element(request.begin(), request.end())));
}

// Estop timed with no hostile client, then released, so that the first estop under load
// still trips the latch.
std::vector<EstopTiming> quietEstops(const DaemonProcess& d) {
  std::vector<EstopTiming> runs;
  for (int i = 0; i < 5; ++i) runs.push_back(timedEstop(d));
  report("quiet (no hostile client)", runs);
  const ProcessRun r = d.ctl({"release"});
  EXPECT_EQ(r.code, 0) << r.err;
  return runs;
}

void raiseFileLimit() {
  rlimit l{};
  ::getrlimit(RLIMIT_NOFILE, &l);
  l.rlim_cur = l.rlim_max;
  ::setrlimit(RLIMIT_NOFILE, &l);
}

// The taught room map, built by the fixture test below (ctest fixture hil_room_map; the
// daemon's fault tests use it too).
const std::string kMap = LINENAV_HIL_ROOM_MAP;

std::unique_ptr<DaemonProcess> drivingDaemon(const std::string& name, const DaemonOptions& o = {}) {
  DaemonOptions opts = o;
  opts.map_root = fs::path(kMap).parent_path().string();
  opts.realtime = true;
  auto d = std::make_unique<DaemonProcess>(name, opts);
  const ProcessRun r = d->ctl({"repeat", kMap});
  EXPECT_EQ(r.code, 0) << r.err;
  const bool moving = waitFor([&] { return d->status().at("sim").at("v").get<double>() > 0.1; }, 30.0);
  EXPECT_TRUE(moving) << "the robot never drove: " << d->status().dump() << "\n" << d->log();
  return d;
}

TEST(SecurityFixture, TeachTheRoomMap) {
  const Clock::time_point t0 = Clock::now();
  const sim::WorldDesc w = sim::loadWorld(sim::findWorld("room"));
  sim_loop::TeachOptions o;
  o.builder.keep_images = false;
  const sim_loop::TeachResult r = sim_loop::teach(w, sim::defaultIntrinsics(), sim::CameraMount{}, o);
  fs::remove_all(kMap);
  fs::create_directories(fs::path(kMap).parent_path());
  map::saveMap(r.map, kMap, map::SaveOptions{false});
  std::printf("[security] room map: %zu key images, taught in %.1f s\n", r.map.size(), secondsSince(t0));
  ASSERT_GT(r.map.size(), 5U);
}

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

// After an e-stop in repeat, release used to let the robot drive on at 0.15 m/s. Now it stays
// stopped until an operator's resume, which then drives it again.
TEST(Security, ReleaseAfterAnEstopInRepeatLeavesTheRobotStoppedUntilResume) {
  auto d = drivingDaemon("release");
  ASSERT_EQ(d->ctl({"estop"}).code, 0);
  ASSERT_TRUE(waitFor([&] { return d->status().at("sim").at("v").get<double>() == 0.0; }, 2.0));
  const ProcessRun rel = d->ctl({"release"});
  ASSERT_EQ(rel.code, 0) << rel.err;
  const Stillness s = watchRobot(*d, 5.0);
  const json st = d->status();
  std::printf(
      "[security] after release: %d samples over 5 s, max |v| %.4f m/s, max |omega| %.4f rad/s, max setpoint "
      "%.4f, moved %.4f m, turned %.4f rad, modes %s, motors %s\n",
      s.samples, s.max_v, s.max_omega, s.max_commanded, s.moved_m, s.turned_rad, s.modes.c_str(),
      s.motors_enabled ? "enabled" : "off");
  EXPECT_GE(s.samples, 50);
  EXPECT_EQ(s.max_v, 0.0);
  EXPECT_EQ(s.max_omega, 0.0);
  EXPECT_EQ(s.max_commanded, 0.0);
  EXPECT_LT(s.moved_m, 1e-4);
  EXPECT_EQ(s.modes, "paused");
  EXPECT_FALSE(s.motors_enabled) << "release enabled the motors";
  EXPECT_FALSE(st.at("estop").get<bool>());
  EXPECT_FALSE(st.at("armed").get<bool>());
  // The operator's command is what moves it.
  const ProcessRun resumed = d->ctl({"resume"});
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_TRUE(waitFor([&] { return d->status().at("sim").at("v").get<double>() > 0.05; }, 30.0)) << d->status().dump();
}

// A map in the config is loaded, not driven: it used to start the repeat on its own.
TEST(Security, AStartWithNavigationMapSetNeverDrives) {
  DaemonOptions o;
  o.navigation_map = kMap;
  o.map_root = fs::path(kMap).parent_path().string();
  DaemonProcess d("preload", o);
  const Stillness s = watchRobot(d, 5.0);
  const json st = d.status();
  std::printf(
      "[security] preloaded map: %d samples over 5 s, max |v| %.4f, max setpoint %.4f, moved %.4f m, modes %s, "
      "key images %d\n",
      s.samples, s.max_v, s.max_commanded, s.moved_m, s.modes.c_str(), st.at("key_images").get<int>());
  EXPECT_GE(s.samples, 50);
  EXPECT_EQ(s.max_v, 0.0);
  EXPECT_EQ(s.max_omega, 0.0);
  EXPECT_EQ(s.max_commanded, 0.0);
  EXPECT_LT(s.moved_m, 1e-4);
  EXPECT_EQ(s.modes, "paused");
  EXPECT_EQ(st.at("map"), kMap);
  EXPECT_GT(st.at("key_images").get<int>(), 5);
  EXPECT_FALSE(st.at("armed").get<bool>());
}

// kill -9 while repeating: the armed marker is left behind, and the next daemon starts
// latched (unclean_restart) with the robot's motors off; it never moves and refuses to.
TEST(Security, KilledDuringARepeatTheDaemonComesBackLatchedAndTheRobotNeverMoves) {
  const fs::path state = tempDir("kill9-state");
  DaemonOptions o;
  o.state_dir = state;
  {
    auto d = drivingDaemon("kill9-a", o);
    EXPECT_TRUE(fs::exists(state / "armed.json"));
    d->kill9();
  }
  o.map_root = fs::path(kMap).parent_path().string();
  DaemonProcess d("kill9-b", o);
  const json st = d.status();
  const Stillness s = watchRobot(d, 5.0);
  const ProcessRun repeat = d.ctl({"repeat", kMap});
  const ProcessRun resume = d.ctl({"resume"});
  const json after = d.status();
  std::printf(
      "[security] after kill -9: estop %s (%s: %s); 5 s: max |v| %.4f, max setpoint %.4f, moved %.4f m, motors "
      "%s; repeat refused: %s",
      st.at("estop").get<bool>() ? "latched" : "released", st.at("estop_reason").get<std::string>().c_str(),
      st.at("estop_detail").get<std::string>().c_str(), s.max_v, s.max_commanded, s.moved_m,
      s.motors_enabled ? "enabled" : "off", repeat.err.c_str());
  EXPECT_TRUE(st.at("estop").get<bool>());
  EXPECT_EQ(st.at("estop_reason"), "unclean_restart");
  EXPECT_TRUE(fs::exists(state / "estop.json"));
  EXPECT_FALSE(fs::exists(state / "armed.json"));
  EXPECT_EQ(s.max_v, 0.0);
  EXPECT_EQ(s.max_commanded, 0.0);
  EXPECT_LT(s.moved_m, 1e-4);
  EXPECT_FALSE(s.motors_enabled);
  EXPECT_NE(repeat.code, 0);
  EXPECT_NE(repeat.err.find("emergency stop latched (unclean_restart)"), std::string::npos) << repeat.err;
  EXPECT_NE(resume.code, 0);
  EXPECT_EQ(after.at("mode"), "idle");
  EXPECT_EQ(after.at("sim").at("v").get<double>(), 0.0);
  fs::remove_all(state);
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
