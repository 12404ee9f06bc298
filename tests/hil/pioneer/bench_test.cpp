// SPDX-License-Identifier: MIT
// The Pioneer driver against the simulated Pioneer over a pty: the same code path as the
// robot on /dev/ttyUSB0 (termios, TIOCEXCL, ARCOS), with the controller simulated.
// Tolerances are stated at each check; the measured figures are printed.
#include <gtest/gtest.h>
#include <sched.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <thread>

#include "linenav/drivers/devices/simulated.hpp"
#include "linenav/drivers/pioneer/arcos_robot.hpp"
#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/pioneer/sip.hpp"
#include "linenav/drivers/sim/kinematics.hpp"
#include "linenav/drivers/sim/pioneer/open_robot.hpp"
#include "linenav/drivers/sim/pioneer/sim_pioneer.hpp"
#include "linenav/tests/support/wait.hpp"

namespace linenav::pioneer {
namespace {

using namespace std::chrono_literals;

double ms(core::Duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

ArcosOptions benchOptions() {
  ArcosOptions o;
  o.sync_timeout = 200ms;
  o.sync_attempts = 4;
  o.command_period = 200ms;
  o.link_timeout = 500ms;
  return o;
}

class PioneerBench : public ::testing::Test {
 protected:
  void SetUp() override { sim_ = sim::SimulatedPioneer::onPty(""); }

  std::unique_ptr<ArcosRobot> connectRobot(ArcosOptions o = benchOptions()) {
    auto robot = std::make_unique<ArcosRobot>(sim_->address(), std::move(o));
    robot->connect();
    return robot;
  }

  std::unique_ptr<sim::SimulatedPioneer> sim_;
};

TEST_F(PioneerBench, HandshakeNamesTheRobotAndOpensTheSession) {
  auto robot = connectRobot();
  const RobotIdentity id = robot->identity();
  EXPECT_EQ(id.name, "linenav-sim");
  EXPECT_EQ(id.robot_class, "Pioneer");
  EXPECT_EQ(id.subclass, "p3dx-sh");
  EXPECT_TRUE(id.model_known);
  EXPECT_DOUBLE_EQ(robot->model().dist_conv_mm, 1.0);
  ASSERT_TRUE(test::waitFor([&] { return robot->state().motors_enabled; }, 1s)) << "ENABLE 1 not reflected in SIPs";
  // Each array fires one transducer per 40 ms: all 16 have reported within 320 ms.
  EXPECT_TRUE(test::waitFor([&] { return robot->state().sonar_seen == 0xFFFFu; }, 1s)) << "16 sonars reported";
  const RobotState s = robot->state();
  EXPECT_EQ(s.link, LinkState::kConnected);
  EXPECT_GT(s.sips, 0u);
  EXPECT_NEAR(s.battery_v, 12.8, 1e-9);
  EXPECT_NEAR(s.sonar_m[7], 5.0, 1e-9) << "no world: no echo, the max range";
  EXPECT_EQ(s.malformed_sonar, 0u);
  EXPECT_EQ(sim_->truth().session, sim::SessionState::kOpen);
  EXPECT_EQ(sim_->truth().sessions, 1u);
}

TEST_F(PioneerBench, SipsArriveEveryHundredMilliseconds) {
  auto robot = connectRobot();
  const RobotState a = robot->state();
  ASSERT_GE(a.sips, 1u) << "the SIP that ended the handshake is counted";
  std::this_thread::sleep_for(1s);
  const RobotState b = robot->state();
  const double period_ms = ms(b.sip_time - a.sip_time) / static_cast<double>(b.sips - a.sips);
  std::printf("measured SIP period: %.1f ms over %llu SIPs\n", period_ms,
              static_cast<unsigned long long>(b.sips - a.sips));
  EXPECT_NEAR(period_ms, 100.0, 5.0);
}

TEST_F(PioneerBench, DrivesAtTheCommandedSpeed) {
  auto robot = connectRobot();
  robot->command({0.3, 0.0});
  // 0.3 m/s at 0.3 m/s^2 takes 1 s.
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v == 0.3; }, 2s)) << sim_->truth().velocity.v;
  EXPECT_NEAR(sim_->truth().commanded.v, 0.3, 1e-9);
  std::this_thread::sleep_for(250ms);  // two SIPs at full speed
  EXPECT_NEAR(robot->state().v, 0.3, 0.0005);  // wheel speeds in 1 mm/s
  EXPECT_GT(robot->state().pose.x, 0.1);
  EXPECT_NEAR(robot->state().pose.y, 0.0, 0.002);
}

TEST_F(PioneerBench, OdometryMatchesTheCommandedMotion) {
  auto robot = connectRobot();
  robot->command({0.25, 0.3});
  // What ARCOS can carry: VEL in 1 mm/s, RVEL in 1 deg/s (0.3 rad/s is sent as 17 deg/s).
  const double v = velocityFromArgument(velocityArgument(0.25, robot->model()));
  const double omega = rotVelocityFromArgument(rotVelocityArgument(0.3, robot->model()));
  // Ramp: v needs 0.83 s at 0.3 m/s^2, omega 0.17 s at 100 deg/s^2.
  ASSERT_TRUE(test::waitFor([&] { return std::abs(robot->state().v - v) < 0.0015; }, 2s));
  std::this_thread::sleep_for(150ms);
  const RobotState a = robot->state();
  std::this_thread::sleep_for(1s);
  const RobotState b = robot->state();
  // Over a steady second, the SIP poses must follow the arc the command describes.
  const double dt = core::toSeconds(b.sip_time - a.sip_time);
  const core::Pose2 expected = sim::integrateArc(a.pose, v, omega, dt);
  const double position_error = std::hypot(b.pose.x - expected.x, b.pose.y - expected.y);
  const double heading_error = std::abs(core::wrapAngle(b.pose.theta - expected.theta));
  std::printf("odometry vs commanded arc over %.3f s: position error %.2f mm, heading error %.2f mrad\n", dt,
              position_error * 1e3, heading_error * 1e3);
  // SIP receive times jitter by the host's 5 ms poll slice and the simulator's 5 ms
  // physics step: 10 ms at 0.25 m/s is 2.5 mm; quantisation adds 1 mm and 1.5 mrad.
  EXPECT_LT(position_error, 0.005);
  EXPECT_LT(heading_error, 0.005);
  EXPECT_NEAR(b.v, v, 0.0005);
  EXPECT_NEAR(b.omega, omega, 0.0009);  // SIP rotational velocity in 0.1 deg/s

  // Stopped, the host's odometry and the simulator's ground truth agree to quantisation.
  robot->stop();
  ASSERT_TRUE(
      test::waitFor([&] { return sim_->truth().velocity.v == 0.0 && sim_->truth().velocity.omega == 0.0; }, 3s));
  std::this_thread::sleep_for(250ms);  // two more SIPs with the final pose
  const core::Pose2 host = robot->state().pose;
  const core::Pose2 truth = sim_->truth().pose;
  const double final_error = std::hypot(host.x - truth.x, host.y - truth.y);
  std::printf("host odometry vs ground truth at rest: %.2f mm, %.2f mrad\n", final_error * 1e3,
              std::abs(core::wrapAngle(host.theta - truth.theta)) * 1e3);
  EXPECT_LT(final_error, 0.0011);  // 1 mm units, rounded: <= 0.5 mm per axis
  EXPECT_LT(std::abs(core::wrapAngle(host.theta - truth.theta)), 0.0008);  // half of 1.534 mrad
}

TEST_F(PioneerBench, EmergencyStopHaltsTheWheelsWithinOneSipCycle) {
  auto robot = connectRobot();
  robot->command({0.5, 0.0});
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v > 0.45; }, 3s));
  const core::Timestamp t0 = core::now();
  robot->emergencyStop();
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().estop_wheels_stopped != core::Timestamp{}; }, 500ms));
  const sim::SimTruth truth = sim_->truth();
  const double latency_ms = ms(truth.estop_wheels_stopped - t0);
  std::printf("E_STOP: call to wheels stopped on the simulated robot: %.2f ms (SIP cycle 100 ms)\n", latency_ms);
  EXPECT_LT(latency_ms, 100.0);
  EXPECT_EQ(truth.left_wheel, 0.0);
  EXPECT_EQ(truth.right_wheel, 0.0);
  ASSERT_TRUE(test::waitFor([&] { return !sim_->truth().motors_enabled; }, 500ms)) << "E_STOP should turn motors off";
  // Latched: motion commands are refused until the motors are enabled again.
  robot->command({0.3, 0.0});
  EXPECT_EQ(robot->refusedCommands(), 1u);
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(sim_->truth().velocity.v, 0.0);
  EXPECT_TRUE(robot->state().estop_latched);
  robot->enableMotors(true);
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().motors_enabled; }, 500ms));
  robot->command({0.1, 0.0});
  EXPECT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v > 0.05; }, 1s));
}

// A host written with the codec directly, for what ArcosRobot never does (fall silent,
// send SETO or SETA).
class RawHost {
 public:
  explicit RawHost(const std::string& device) : link_(openSerial(device, 9600)) {}

  void send(const Frame& f) { ASSERT_EQ(link_->write(f.view(), 100ms).status, IoStatus::kOk); }

  // Waits for a packet of `type`; returns it, or nullopt after `timeout`.
  std::optional<Packet> expect(std::uint8_t type, core::Duration timeout = 500ms) {
    std::optional<Packet> got;
    std::uint8_t buf[256];
    const core::Timestamp deadline = core::now() + timeout;
    while (!got && core::now() < deadline) {
      const IoResult r = link_->read(buf, 20ms);
      if (r.status == IoStatus::kOk) {
        decoder_.feed({buf, r.bytes}, [&](const Packet& p) {
          if (!got && p.type == type) got = p;
        });
      }
    }
    return got;
  }

  void handshake() {
    for (std::uint8_t step : {command::kSync0, command::kSync1, command::kSync2}) {
      send(encodePacket(step));
      ASSERT_TRUE(expect(step).has_value()) << "no reply to SYNC" << int(step);
    }
    send(encodePacket(command::kOpen));
    send(encodePacket(command::kEnable, std::int16_t{1}));
  }

  // The first standard SIP sent after this call (older ones waiting in the line are
  // discarded), parsed.
  std::optional<Sip> nextSip() {
    link_->discardInput();
    decoder_.reset();
    std::optional<Sip> sip;
    std::uint8_t buf[256];
    const core::Timestamp deadline = core::now() + 500ms;
    while (!sip && core::now() < deadline) {
      const IoResult r = link_->read(buf, 20ms);
      if (r.status != IoStatus::kOk) continue;
      decoder_.feed({buf, r.bytes}, [&](const Packet& p) {
        if (!sip) sip = parseSip(p);
      });
    }
    return sip;
  }

 private:
  std::unique_ptr<Transport> link_;
  PacketDecoder decoder_;
};

TEST_F(PioneerBench, SilentHostIsStoppedByTheSimulatedWatchdog) {
  RawHost host(sim_->address());
  host.handshake();
  host.send(encodePacket(command::kVel, std::int16_t{200}));
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v > 0.19; }, 2s));
  // From here the host says nothing.
  const core::Timestamp last_command = sim_->truth().last_command_time;
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().watchdog_trips > 0; }, 3s)) << "watchdog never fired";
  const sim::SimTruth tripped = sim_->truth();
  const double silence_ms = ms(tripped.watchdog_tripped_at - last_command);
  std::printf("simulated watchdog fired after %.1f ms of silence (configured 2000 ms)\n", silence_ms);
  EXPECT_GE(silence_ms, 2000.0);
  EXPECT_LT(silence_ms, 2050.0);  // one 5 ms physics step, plus slack for a loaded machine
  // Decelerating from 0.2 m/s at 0.3 m/s^2: stopped within 0.67 s.
  EXPECT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v == 0.0; }, 1s));
}

TEST_F(PioneerBench, SetoMovesTheReportedOdometryOriginNotTheRobot) {
  RawHost host(sim_->address());
  host.handshake();
  host.send(encodePacket(command::kVel, std::int16_t{300}));
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().pose.x > 0.2; }, 3s));
  host.send(encodePacket(command::kStop));
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v == 0.0; }, 3s));
  const double x_before = sim_->truth().pose.x;
  host.send(encodePacket(command::kSetO));
  std::this_thread::sleep_for(250ms);
  const auto sip = host.nextSip();
  ASSERT_TRUE(sip.has_value());
  EXPECT_EQ(sip->x, 0);
  EXPECT_EQ(sip->y, 0);
  EXPECT_EQ(sim_->truth().pose.x, x_before);  // the robot did not move
  // A valid command the simulator does not model is counted, not silently dropped.
  const std::uint64_t ignored = sim_->truth().ignored_commands;
  host.send(encodePacket(command::kSetA, std::int16_t{500}));
  EXPECT_TRUE(test::waitFor([&] { return sim_->truth().ignored_commands == ignored + 1; }, 500ms));
}

TEST_F(PioneerBench, CommandsAreRepeatedWithinTheCommandPeriod) {
  auto robot = connectRobot();
  robot->command({0.1, 0.1});
  std::this_thread::sleep_for(100ms);
  const std::uint64_t before = sim_->truth().commands;
  std::this_thread::sleep_for(1s);
  const std::uint64_t received = sim_->truth().commands - before;
  std::printf("simulated robot received %llu commands in 1 s of one unchanged command (VEL + RVEL every 200 ms)\n",
              static_cast<unsigned long long>(received));
  EXPECT_GE(received, 8u);
  EXPECT_LE(received, 12u);
}

TEST_F(PioneerBench, Vel2CarriesWheelSpeeds) {
  ArcosOptions o = benchOptions();
  o.use_vel2 = true;
  auto robot = connectRobot(o);
  robot->command({0.2, 0.5});
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().commanded.v > 0.0; }, 1s));
  const sim::SimTruth t = sim_->truth();
  // Wheels in 20 mm/s steps: each wheel within 10 mm/s of what was asked.
  const double track = robot->model().trackWidth();
  EXPECT_NEAR(t.commanded.v, 0.2, 0.01);
  EXPECT_NEAR(t.commanded.omega, 0.5, 0.02 / track);
  robot->commandWheels(-0.1, 0.1);
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().commanded.v == 0.0; }, 1s));
  EXPECT_NEAR(sim_->truth().commanded.omega, 0.2 / track, 1e-9);
}

TEST_F(PioneerBench, CorruptedAndDroppedBytesAreSurvived) {
  auto robot = connectRobot();
  robot->command({0.2, 0.1});
  // Per byte: about one SIP in five is damaged (a SIP carries about 5 sonar readings, 52
  // bytes in all).
  sim_->setByteCorruptProbability(0.003);
  sim_->setByteDropProbability(0.001);
  std::this_thread::sleep_for(2500ms);
  sim_->setByteCorruptProbability(0.0);
  sim_->setByteDropProbability(0.0);
  const RobotState s = robot->state();
  const sim::SimTruth t = sim_->truth();
  std::printf("under faults: %llu bytes corrupted, %llu dropped by the simulator; host dropped %llu bad packets, "
              "skipped %llu bytes, %llu malformed SIPs, kept %llu SIPs\n",
              static_cast<unsigned long long>(t.bytes_corrupted), static_cast<unsigned long long>(t.bytes_dropped),
              static_cast<unsigned long long>(s.bad_packets), static_cast<unsigned long long>(s.garbage_bytes),
              static_cast<unsigned long long>(s.malformed_sips), static_cast<unsigned long long>(s.sips));
  EXPECT_EQ(s.link, LinkState::kConnected);
  EXPECT_GT(t.bytes_corrupted + t.bytes_dropped, 0u);
  EXPECT_GT(s.bad_packets, 0u);
  EXPECT_GT(s.sips, 15u);
  // Positions are absolute in every SIP, so lost SIPs cost no odometry.
  robot->stop();
  ASSERT_TRUE(
      test::waitFor([&] { return sim_->truth().velocity.v == 0.0 && sim_->truth().velocity.omega == 0.0; }, 3s));
  std::this_thread::sleep_for(250ms);
  const core::Pose2 host = robot->state().pose;
  const core::Pose2 truth = sim_->truth().pose;
  EXPECT_LT(std::hypot(host.x - truth.x, host.y - truth.y), 0.0011);
}

TEST_F(PioneerBench, VanishedPeerIsDetectedWithinTheLinkTimeout) {
  auto robot = connectRobot();  // link_timeout 500 ms
  ASSERT_TRUE(test::waitFor([&] { return robot->state().sips > 2; }, 1s));
  const core::Timestamp last_sip = robot->state().sip_time;
  sim_->setHang(true);
  ASSERT_TRUE(test::waitFor([&] { return robot->state().link == LinkState::kLost; }, 2s));
  const core::Timestamp detected = core::now();
  const RobotState s = robot->state();
  const double after_last_sip = ms(detected - s.sip_time);
  std::printf("hung controller detected %.1f ms after its last SIP (link_timeout 500 ms): %s\n", after_last_sip,
              s.reason().c_str());
  EXPECT_GE(ms(detected - last_sip), 500.0);
  EXPECT_LT(after_last_sip, 600.0);  // one 5 ms poll slice, plus slack for a loaded machine
  EXPECT_NE(s.reason().find("no SIP"), std::string::npos) << s.reason();
}

TEST_F(PioneerBench, LostLinkAsksTheRobotToStop) {
  auto robot = connectRobot();
  robot->command({0.3, 0.0});
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v > 0.2; }, 2s));
  // SIPs vanish but the simulator still reads: the driver's parting VEL 0 must get through.
  sim_->setSipDelay(10s);
  ASSERT_TRUE(test::waitFor([&] { return robot->state().link == LinkState::kLost; }, 2s));
  EXPECT_TRUE(test::waitFor([&] { return sim_->truth().commanded.v == 0.0; }, 200ms));
  EXPECT_EQ(sim_->truth().watchdog_trips, 0u) << "the stop came from the driver, not the watchdog";
}

TEST_F(PioneerBench, SipsDelayedWithinTheLinkTimeoutAreTolerated) {
  auto robot = connectRobot();  // link_timeout 500 ms
  sim_->setSipDelay(300ms);
  std::this_thread::sleep_for(1500ms);
  const RobotState s = robot->state();
  EXPECT_EQ(s.link, LinkState::kConnected) << s.reason();
  EXPECT_GT(s.sips, 10u);
  // A longer delay opens a gap longer than the link timeout.
  sim_->setSipDelay(900ms);
  EXPECT_TRUE(test::waitFor([&] { return robot->state().link == LinkState::kLost; }, 2s));
}

TEST_F(PioneerBench, ClosedConnectionIsDetectedAtOnce) {
  auto robot = connectRobot();
  const core::Timestamp t0 = core::now();
  sim_->disconnect();
  ASSERT_TRUE(test::waitFor([&] { return robot->state().link == LinkState::kLost; }, 1s));
  const double latency = ms(core::now() - t0);
  std::printf("pty hang-up detected in %.1f ms: %s\n", latency, robot->state().reason().c_str());
  EXPECT_LT(latency, 100.0);
  EXPECT_NE(robot->state().reason().find("closed"), std::string::npos);
}

TEST_F(PioneerBench, ReconnectPolicyAlwaysResumesAfterAHang) {
  ArcosOptions o = benchOptions();
  o.reconnect = ReconnectPolicy::kAlways;
  o.reconnect_delay = 100ms;
  auto robot = connectRobot(o);
  sim_->setHang(true);
  ASSERT_TRUE(test::waitFor([&] { return robot->state().link == LinkState::kLost; }, 2s));
  sim_->setHang(false);
  // The simulator still has the old session open: the driver must CLOSE it and handshake.
  ASSERT_TRUE(test::waitFor([&] { return robot->state().link == LinkState::kConnected; }, 3s))
      << robot->state().reason();
  EXPECT_EQ(robot->state().reconnects, 1u);
  EXPECT_EQ(sim_->truth().sessions, 2u);
  robot->command({0.1, 0.0});
  EXPECT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v > 0.05; }, 2s));
}

TEST_F(PioneerBench, CleanDisconnectStopsTurnsMotorsOffAndCloses) {
  auto robot = connectRobot();
  robot->command({0.3, 0.0});
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v > 0.2; }, 2s));
  robot->disconnect();
  ASSERT_TRUE(test::waitFor([&] { return sim_->truth().session == sim::SessionState::kWaitSync0; }, 500ms));
  const sim::SimTruth t = sim_->truth();
  EXPECT_FALSE(t.motors_enabled);
  EXPECT_EQ(t.commanded.v, 0.0);
  EXPECT_EQ(t.velocity.v, 0.0);  // ENABLE 0 stops the wheels at once
  EXPECT_EQ(robot->state().link, LinkState::kDisconnected);
}

// The thread that writes to the robot is pinned and runs SCHED_FIFO at the priority asked
// for (conf/linenavd.yaml: 85, above every stage), as the kernel reports it. Skipped, saying
// why, where this process may not take SCHED_FIFO; tests/system/verify_unit_rt.sh checks the
// same under the systemd unit's restrictions.
TEST_F(PioneerBench, IoThreadIsPinnedAndRunsAtItsRealTimePriority) {
  const int cpu = static_cast<int>(std::thread::hardware_concurrency()) - 1;
  ArcosOptions o = benchOptions();
  o.io_cpu = cpu;
  o.io_priority = 85;
  auto robot = connectRobot(o);
  const core::ThreadReport& report = robot->ioThread();
  EXPECT_TRUE(report.pinned) << report.warning;
  if (!report.realtime) GTEST_SKIP() << "SCHED_FIFO not available here: " << report.warning;
  pid_t tid = 0;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    std::getline(comm, name);
    if (name == "arcos-io") tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
  }
  ASSERT_NE(tid, 0) << "no thread named arcos-io";
  EXPECT_EQ(::sched_getscheduler(tid), SCHED_FIFO);
  sched_param param{};
  ASSERT_EQ(::sched_getparam(tid, &param), 0);
  EXPECT_EQ(param.sched_priority, 85);
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(::sched_getaffinity(tid, sizeof set, &set), 0);
  EXPECT_EQ(CPU_COUNT(&set), 1);
  EXPECT_TRUE(CPU_ISSET(cpu, &set));
  std::printf("[bench] arcos-io thread %d: SCHED_FIFO %d on cpu %d\n", tid, param.sched_priority, cpu);
  robot->command({0.1, 0.0});  // and it still serves the port
  EXPECT_TRUE(test::waitFor([&] { return sim_->truth().velocity.v > 0.05; }, 2s));
}

TEST_F(PioneerBench, HandshakeFailsClearlyWhenNothingAnswers) {
  sim_->setHang(true);
  ArcosOptions o = benchOptions();
  o.sync_attempts = 2;
  o.sync_timeout = 100ms;
  ArcosRobot robot(sim_->address(), o);
  try {
    robot.connect();
    FAIL() << "connect() should fail";
  } catch (const RobotError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(sim_->address()), std::string::npos) << msg;
    EXPECT_NE(msg.find("no reply to SYNC0 in 2 attempts"), std::string::npos) << msg;
  }
  EXPECT_EQ(robot.state().link, LinkState::kDisconnected);
}

TEST(PioneerBenchTcp, DriverRunsOverTcpLikeMobileSim) {
  auto sim = sim::SimulatedPioneer::onTcp("127.0.0.1", 0);
  ASSERT_GT(sim->port(), 0);
  ArcosRobot robot(sim->address(), benchOptions());
  robot.connect();
  EXPECT_EQ(robot.identity().subclass, "p3dx-sh");
  robot.command({0.2, 0.0});
  EXPECT_TRUE(test::waitFor([&] { return robot.state().v > 0.1; }, 2s));
  robot.disconnect();
  // A second host after the first left gets a fresh session.
  ArcosRobot again(sim->address(), benchOptions());
  again.connect();
  EXPECT_EQ(again.state().link, LinkState::kConnected);
  EXPECT_EQ(sim->truth().sessions, 2u);
}

TEST(PioneerBenchSimAddress, SimAddressRunsTheRealDriverOverAPty) {
  const devices::DeviceRegistry registry = devices::allDevices();
  std::unique_ptr<Robot> robot = devices::openRobot("sim:", benchOptions(), registry);
  auto* simulated = dynamic_cast<sim::SimulatedRobot*>(robot.get());
  ASSERT_NE(simulated, nullptr);
  EXPECT_EQ(simulated->simulator().address().rfind("/dev/pts/", 0), 0u) << simulated->simulator().address();
  robot->connect();
  EXPECT_EQ(robot->identity().name, "linenav-sim");
  robot->command({0.2, 0.0});
  // Ground truth readable from this thread while the simulator's thread moves it.
  EXPECT_TRUE(test::waitFor([&] { return simulated->simulator().truth().pose.x > 0.02; }, 2s));
  EXPECT_NEAR(simulated->simulator().truth().commanded.v, 0.2, 1e-9);
  robot->disconnect();
  EXPECT_THROW((void)devices::openRobot("udp:1.2.3.4:5", {}, registry), RobotError);
  EXPECT_THROW((void)devices::openRobot("tcp:nohost", {}, registry), RobotError);
}

}  // namespace
}  // namespace linenav::pioneer
