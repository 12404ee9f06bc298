// SPDX-License-Identifier: MIT
// The simulated Pioneer's sonar through the real driver: ranges of a known wall reach
// RobotState per transducer, a person added at run time is heard, SONAR 0 / 1 stop and
// restart the readings on the wire, and silent or garbage sonar is survived and counted.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "linenav/drivers/pioneer/arcos_robot.hpp"
#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/pioneer/sip.hpp"
#include "linenav/drivers/sim/pioneer/sim_pioneer.hpp"
#include "linenav/tests/support/wait.hpp"

namespace linenav::pioneer {
namespace {

using namespace std::chrono_literals;

ArcosOptions benchOptions() {
  ArcosOptions o;
  o.sync_timeout = 200ms;
  o.sync_attempts = 4;
  o.command_period = 200ms;
  o.link_timeout = 500ms;
  o.enable_motors = false;
  return o;
}

std::vector<sim::Segment2> wallAhead(double x) {
  return {{{x, -20.0}, {x, 20.0}, "wall 0"}};
}

TEST(SonarBench, WallRangesReachTheDriverPerTransducer) {
  sim::SimPioneerOptions o;
  o.obstacles = wallAhead(2.0);
  auto sim = sim::SimulatedPioneer::onPty("", o);
  ArcosRobot robot(sim->address(), benchOptions());
  robot.connect();
  ASSERT_TRUE(test::waitFor([&] { return robot.state().sonar_seen == 0xFFFFu; }, 2s));
  const core::Timestamp first = robot.state().sonar_time[3];
  ASSERT_TRUE(test::waitFor([&] { return robot.state().sonar_time[3] > first; }, 1s)) << "transducer 3 refires";
  const RobotState s = robot.state();
  // The beam geometry (tests/unit/drivers/sim/sim_sonar_test.cpp): 2 - 0.166 m for the
  // central pair, the 15 deg edge ray for +-30 deg, nothing at +-90 deg nor behind.
  const double sd3 = 0.01 + 0.01 * 1.834;
  EXPECT_NEAR(s.sonar_m[3], 1.834, 4 * sd3 + 0.001);
  EXPECT_NEAR(s.sonar_m[4], 1.834, 4 * sd3 + 0.001);
  EXPECT_NEAR(s.sonar_m[2], 1.852 / std::cos(15.0 * std::numbers::pi / 180), 4 * (0.01 + 0.0192) + 0.001);
  EXPECT_DOUBLE_EQ(s.sonar_m[0], 5.0);
  EXPECT_DOUBLE_EQ(s.sonar_m[7], 5.0);
  for (std::size_t i = 8; i < 16; ++i) EXPECT_DOUBLE_EQ(s.sonar_m[i], 5.0) << i;
  EXPECT_EQ(s.malformed_sonar, 0u);
  const sim::SimTruth t = sim->truth();
  const double per_sip = static_cast<double>(t.sonar_readings) / static_cast<double>(t.sips_sent);
  std::printf("%llu readings in %llu SIPs: %.2f per SIP (2 arrays x 100 ms / 40 ms = 5)\n",
              static_cast<unsigned long long>(t.sonar_readings), static_cast<unsigned long long>(t.sips_sent), per_sip);
  EXPECT_GT(per_sip, 3.5);
  EXPECT_LT(per_sip, 6.0);

  // A person steps in 1 m ahead.
  sim->setDynamicObstacles({{{1.0, -0.2}, {1.0, 0.2}, "person p1"}});
  ASSERT_TRUE(test::waitFor([&] { return robot.state().sonar_m[3] < 1.0; }, 1s)) << robot.state().sonar_m[3];
  EXPECT_NEAR(robot.state().sonar_m[3], 1.0 - 0.166, 0.06);
  sim->setDynamicObstacles({});
  ASSERT_TRUE(test::waitFor([&] { return robot.state().sonar_m[3] > 1.5; }, 1s)) << "the person left";
  robot.disconnect();
}

TEST(SonarBench, SilentAndGarbageSonarAreSurvivedAndCounted) {
  auto sim = sim::SimulatedPioneer::onPty("", {});
  ArcosRobot robot(sim->address(), benchOptions());
  robot.connect();
  ASSERT_TRUE(test::waitFor([&] { return robot.state().sonar_seen == 0xFFFFu; }, 2s));
  sim->setSonarFault(sim::SonarFault::kSilent);
  std::this_thread::sleep_for(200ms);  // let the SIPs in flight arrive
  const RobotState quiet = robot.state();
  std::this_thread::sleep_for(300ms);
  const RobotState later = robot.state();
  EXPECT_GT(later.sips, quiet.sips + 1) << "SIPs keep coming";
  EXPECT_EQ(later.sonar_time, quiet.sonar_time) << "but no readings";
  sim->setSonarFault(sim::SonarFault::kGarbage);
  ASSERT_TRUE(test::waitFor([&] { return robot.state().malformed_sonar > 10; }, 2s))
      << "readings for sonar the robot does not have are counted";
  EXPECT_EQ(robot.state().link, LinkState::kConnected);
  std::printf("garbage: %llu readings dropped for bad indices\n",
              static_cast<unsigned long long>(robot.state().malformed_sonar));
  robot.disconnect();
}

// Contact closes the bumper segments it touches, in the SIP's stall-and-bumpers word, and
// the driver reads them; nothing touching, nothing pressed.
TEST(SonarBench, ContactClosesTheBumperSegmentsItTouches) {
  auto sim = sim::SimulatedPioneer::onPty("", {});  // at the origin, facing +x
  ArcosRobot robot(sim->address(), benchOptions());
  robot.connect();
  const ModelParams model = modelFor("Pioneer", "p3dx-sh");
  const auto pressed = [&](std::uint8_t front, std::uint8_t rear) {
    return test::waitFor([&] { return robot.state().front_bumpers == front && robot.state().rear_bumpers == rear; },
                         1s);
  };
  ASSERT_TRUE(pressed(0, 0));
  // A person's front edge 5 mm ahead of the bumper, across the middle: the middle three.
  sim->setDynamicObstacles({{{model.length_front_m + 0.005, -0.12}, {model.length_front_m + 0.005, 0.12}, "person"}});
  EXPECT_TRUE(pressed(0b01110, 0)) << int(robot.state().front_bumpers);
  EXPECT_EQ(sim->truth().front_bumpers, 0b01110);
  // At the front left corner only: segment 0.
  sim->setDynamicObstacles({{{model.length_front_m - 0.02, model.width_m / 2 + 0.004},
                             {model.length_front_m + 0.05, model.width_m / 2 + 0.004},
                             "door frame"}});
  EXPECT_TRUE(pressed(0b00001, 0)) << int(robot.state().front_bumpers);
  // Behind, across the whole width: every rear segment.
  sim->setDynamicObstacles({{{-model.length_rear_m - 0.005, -1.0}, {-model.length_rear_m - 0.005, 1.0}, "wall"}});
  EXPECT_TRUE(pressed(0, 0b11111)) << int(robot.state().rear_bumpers);
  // 3 cm away: nothing.
  sim->setDynamicObstacles({{{model.length_front_m + 0.03, -1.0}, {model.length_front_m + 0.03, 1.0}, "wall"}});
  EXPECT_TRUE(pressed(0, 0));
  robot.disconnect();
}

// A bare ARCOS host on TCP, to send SONAR itself (the driver has no reason to).
class RawHost {
 public:
  explicit RawHost(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawHost() { ::close(fd_); }
  RawHost(const RawHost&) = delete;
  RawHost& operator=(const RawHost&) = delete;
  [[nodiscard]] bool connected() const { return connected_; }
  void send(const Frame& f) { ASSERT_EQ(::write(fd_, f.bytes.data(), f.size), static_cast<ssize_t>(f.size)); }
  // SIPs received during `d`: how many, and how many sonar readings they carried.
  std::pair<int, int> collect(core::Duration d) {
    int sips = 0;
    int readings = 0;
    const core::Timestamp until = core::now() + d;
    std::array<std::uint8_t, 512> buf{};
    while (core::now() < until) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const ssize_t n = ::read(fd_, buf.data(), buf.size());
      if (n <= 0) break;
      decoder_.feed({buf.data(), static_cast<std::size_t>(n)}, [&](const Packet& pk) {
        if (const auto sip = parseSip(pk)) {
          ++sips;
          readings += sip->sonar_count;
        }
      });
    }
    return {sips, readings};
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  PacketDecoder decoder_;
};

TEST(SonarBench, SonarCommandTurnsTheReadingsOffAndOn) {
  auto sim = sim::SimulatedPioneer::onTcp("127.0.0.1", 0, {});
  RawHost host(sim->port());
  ASSERT_TRUE(host.connected());
  for (const std::uint8_t c : {command::kSync0, command::kSync1, command::kSync2, command::kOpen}) {
    host.send(encodePacket(c));
    (void)host.collect(50ms);
  }
  ASSERT_EQ(sim->truth().session, sim::SessionState::kOpen);
  const auto on = host.collect(300ms);
  EXPECT_GE(on.first, 2);
  EXPECT_GE(on.second, 2 * on.first) << "sonar fire from OPEN on";
  host.send(encodePacket(command::kSonar, static_cast<std::int16_t>(0)));
  (void)host.collect(150ms);
  const auto off = host.collect(300ms);
  EXPECT_GE(off.first, 2) << "SIPs go on";
  EXPECT_EQ(off.second, 0) << "with no readings";
  EXPECT_FALSE(sim->truth().sonar_on);
  host.send(encodePacket(command::kSonar, static_cast<std::int16_t>(1)));
  (void)host.collect(150ms);
  const auto again = host.collect(300ms);
  EXPECT_GE(again.second, 2 * again.first);
  std::printf("SIPs / readings: on %d/%d, off %d/%d, on again %d/%d\n", on.first, on.second, off.first, off.second,
              again.first, again.second);
}

}  // namespace
}  // namespace linenav::pioneer
