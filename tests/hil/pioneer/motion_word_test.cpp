// SPDX-License-Identifier: MIT
// The ARCOS driver's motion setpoint and e-stop latch as one lock-free word: values survive
// the packing to the protocol's resolution, an e-stop refuses every later command, enabling
// the motors again restarts from zero, and no command computed before an e-stop survives it
// however the threads interleave (labelled concurrency: TSan runs it in CI).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "linenav/drivers/pioneer/arcos_robot.hpp"

namespace linenav::pioneer {
namespace {

using Motion = ArcosRobot::Motion;

TEST(MotionWord, PackingKeepsValuesFinerThanTheProtocolAndClampsTheRest) {
  for (const double v : {0.0, 0.15, -0.075, 1.2, -1.2, 0.00001}) {
    for (const double w : {0.0, 0.12, -5.23, 5.23, 1e-6}) {
      Motion m;
      m.kind = Motion::Kind::kVelocity;
      m.a = v;
      m.b = w;
      const Motion back = ArcosRobot::unpack(ArcosRobot::pack(m));
      EXPECT_EQ(back.kind, Motion::Kind::kVelocity);
      EXPECT_NEAR(back.a, v, 0.5e-5);
      EXPECT_NEAR(back.b, w, 0.5e-6);
      EXPECT_FALSE(back.latched);
    }
  }
  Motion wheels;
  wheels.kind = Motion::Kind::kWheels;
  wheels.a = -0.3;
  wheels.b = 0.45;
  wheels.latched = true;
  const Motion back = ArcosRobot::unpack(ArcosRobot::pack(wheels));
  EXPECT_EQ(back.kind, Motion::Kind::kWheels);
  EXPECT_NEAR(back.a, -0.3, 1e-5);
  EXPECT_NEAR(back.b, 0.45, 1e-5);
  EXPECT_TRUE(back.latched);
  Motion huge;
  huge.kind = Motion::Kind::kVelocity;
  huge.a = 1e9;
  huge.b = -1e9;
  const Motion clamped = ArcosRobot::unpack(ArcosRobot::pack(huge));
  EXPECT_GT(clamped.a, 5000.0);
  EXPECT_LT(clamped.b, -1000.0);
}

TEST(MotionWord, AnEstopRefusesLaterCommandsAndEnablingTheMotorsStartsFromZero) {
  ArcosRobot robot("tcp:127.0.0.1:1");  // never connected: the word alone
  robot.command({0.3, 0.1});
  EXPECT_NEAR(robot.setpoint().a, 0.3, 1e-5);
  robot.emergencyStop();
  EXPECT_TRUE(robot.setpoint().latched);
  EXPECT_EQ(robot.setpoint().a, 0.0);
  robot.command({0.2, 0.0});
  robot.commandWheels(0.1, 0.1);
  robot.stop();
  EXPECT_EQ(robot.refusedCommands(), 2U);
  EXPECT_TRUE(robot.setpoint().latched);
  EXPECT_EQ(robot.setpoint().a, 0.0);
  robot.enableMotors(true);
  EXPECT_FALSE(robot.setpoint().latched);
  EXPECT_EQ(robot.setpoint().a, 0.0);
  EXPECT_EQ(robot.setpoint().b, 0.0);
  robot.command({0.2, 0.0});
  EXPECT_NEAR(robot.setpoint().a, 0.2, 1e-5);
}

// Commands from three threads race e-stops: after each e-stop returns, the setpoint must be
// a latched zero until the motors are enabled again (with the old busy-wait lock and a
// separate latch flag, a command checked before the e-stop could land after it and drive
// again at the next enableMotors()).
TEST(MotionWord, NoCommandSurvivesAnEstopWhateverTheInterleaving) {
  ArcosRobot robot("tcp:127.0.0.1:1");
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> issued{0};
  std::vector<std::thread> drivers;
  for (int i = 0; i < 3; ++i) {
    drivers.emplace_back([&, i] {
      while (!stop.load(std::memory_order_relaxed)) {
        robot.command({0.1 * (i + 1), 0.2});
        issued.fetch_add(1, std::memory_order_relaxed);
      }
    });
  }
  while (issued.load() < 1000) std::this_thread::yield();
  int stale = 0;
  int rounds = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
  for (; std::chrono::steady_clock::now() < until; ++rounds) {
    robot.emergencyStop();
    for (int k = 0; k < 20; ++k) {
      const Motion m = robot.setpoint();
      if (!m.latched || m.a != 0.0 || m.b != 0.0) ++stale;
    }
    robot.enableMotors(true);
  }
  stop = true;
  for (std::thread& t : drivers) t.join();
  std::printf("[motion] %d e-stops against %llu commands from 3 threads: %llu refused, %d stale setpoints\n", rounds,
              static_cast<unsigned long long>(issued.load()), static_cast<unsigned long long>(robot.refusedCommands()),
              stale);
  EXPECT_EQ(stale, 0);
  EXPECT_GT(robot.refusedCommands(), 0U);
}

}  // namespace
}  // namespace linenav::pioneer
