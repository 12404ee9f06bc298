// SPDX-License-Identifier: MIT
// The simulated bench behind `linenav profile`: the real ArcosRobot driver over the
// simulated Pioneer's pty, the camera following its ground truth, and the wire tap that lets
// the profile end end-to-end where the command is written.
#include "linenav/drivers/sim/pioneer/sim_bench.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/tests/support/wait.hpp"

namespace linenav::sim {
namespace {

using namespace std::chrono_literals;

// Waits until pred() holds or `limit` passes; returns pred().
TEST(SimBench, WireTapLogsTheCommandAsWrittenBeforeTheRobotReceivesIt) {
  const WorldDesc world = loadWorld(findWorld("room"));
  SimBenchOptions o;
  o.wire_log_capacity = 256;
  SimBench bench(world, o);
  ASSERT_NE(bench.wire(), nullptr);
  ASSERT_NE(bench.camera(), nullptr);

  const core::Timestamp issued = core::now();
  bench.robot().command({0.1, 0.2});
  const std::int16_t vel = pioneer::velocityArgument(0.1, bench.model());
  const std::int16_t rvel = pioneer::rotVelocityArgument(0.2, bench.model());
  const WireLog& log = *bench.wire();
  auto written = [&]() -> const WireWrite* {
    for (std::size_t i = 0; i + 1 < log.size(); ++i) {
      if (log[i].start >= issued && log[i].command == pioneer::command::kVel && log[i].value == vel &&
          log[i + 1].command == pioneer::command::kRVel && log[i + 1].value == rvel) {
        return &log[i + 1];
      }
    }
    return nullptr;
  };
  ASSERT_TRUE(test::waitFor([&] { return written() != nullptr; }, 1s)) << "VEL 100 mm/s + RVEL never written";
  const WireWrite& w = *written();
  EXPECT_TRUE(w.ok);
  EXPECT_GE(w.end, w.start);
  // The driver's I/O thread polls every 5 ms: the write follows the command within a few.
  EXPECT_LT(core::toSeconds(w.end - issued), 0.5);

  // The simulated Pioneer's side received that command no earlier than the write began.
  ASSERT_TRUE(test::waitFor([&] { return bench.robot().simulator().truth().commanded.v > 0.05; }, 1s));
  const SimTruth truth = bench.robot().simulator().truth();
  EXPECT_NEAR(truth.commanded.v, 0.1, 0.002);
  EXPECT_NEAR(truth.commanded.omega, 0.2, 0.02);
  EXPECT_GE(truth.last_command_time, log[0].start);
}

TEST(SimBench, WireTapIgnoresPacketsThatAreNotMotionCommands) {
  const WorldDesc world = loadWorld(findWorld("room"));
  SimBenchOptions o;
  o.wire_log_capacity = 256;
  SimBench bench(world, o);
  const WireLog& log = *bench.wire();
  bench.robot().command({0.05, 0.0});
  ASSERT_TRUE(test::waitFor([&] { return log.size() >= 2; }, 1s)) << "the motion command was not logged";
  // From here the driver writes E_STOP, ENABLE 0 and then only PULSE (every 200 ms): none
  // of them is a motion command, so nothing more may be logged.
  bench.robot().emergencyStop();
  std::this_thread::sleep_for(50ms);
  const std::size_t before = log.size();
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(log.size(), before) << "packets other than VEL/RVEL/VEL2 were logged";
  for (std::size_t i = 0; i < log.size(); ++i) {
    const std::uint8_t c = log[i].command;
    EXPECT_TRUE(c == pioneer::command::kVel || c == pioneer::command::kRVel || c == pioneer::command::kVel2)
        << "logged command " << int(c);
  }
  EXPECT_GT(bench.robot().simulator().truth().estops, 0u) << "the E_STOP did reach the robot";
}

TEST(SimBench, CameraRendersFromTheSimulatedRobotsPose) {
  const WorldDesc world = loadWorld(findWorld("room"));
  SimBench bench(world, {});
  cv::Mat image(480, 640, CV_8UC1);
  const camera::GrabResult g = bench.camera()->grab(image, 1s);
  ASSERT_TRUE(g.ok());
  ASSERT_TRUE(g.ground_truth.has_value());
  const core::Pose2 start = Path(world.path.waypoints).start();
  EXPECT_NEAR(g.ground_truth->x, start.x, 0.01);
  EXPECT_NEAR(g.ground_truth->y, start.y, 0.01);
  EXPECT_LE(g.capture_time, g.receive_time);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0], 5.0) << "a blank image: nothing rendered";
}

}  // namespace
}  // namespace linenav::sim
