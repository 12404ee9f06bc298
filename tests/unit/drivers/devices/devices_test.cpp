// SPDX-License-Identifier: MIT
// The device registry: addresses checked without opening anything (the form, and that a
// device node exists), messages that name the key, file and line, and a simulated set
// opened, connected and started through the same factory the daemon uses.
#include "linenav/drivers/devices/devices.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "linenav/drivers/devices/check.hpp"
#include "linenav/drivers/devices/simulated.hpp"
#include "linenav/drivers/sim/pioneer/sim_pioneer.hpp"

namespace linenav::devices {
namespace {

namespace fs = std::filesystem;

TEST(Devices, RobotAddressFormsAreCheckedWithoutOpening) {
  const DeviceRegistry all = allDevices();
  EXPECT_EQ(robotScheme("/dev/ttyUSB0"), "/");
  EXPECT_EQ(robotScheme("tcp:localhost:8101"), "tcp");
  EXPECT_EQ(robotScheme("ttyS0"), "");
  EXPECT_EQ(checkRobotAddress("/dev/null", all), "");  // a character device that exists everywhere
  EXPECT_EQ(checkRobotAddress("/dev/ttyNOPE", all), "no such device on this machine");
  EXPECT_EQ(checkRobotAddress("/tmp", all), "not a character device");
  EXPECT_EQ(checkRobotAddress("tcp:localhost:8101", all), "");
  EXPECT_EQ(checkRobotAddress("tcp:localhost:0", all), "robot address 'tcp:localhost:0': expected tcp:HOST:PORT");
  EXPECT_NE(checkRobotAddress("tcp:nohost", all).find("expected tcp:HOST:PORT"), std::string::npos);
  EXPECT_EQ(checkRobotAddress("sim:", all), "");
  EXPECT_EQ(checkRobotAddress("foo:bar", all),
            "expected one of /dev/ttyS0, /dev/ttyUSB0 (serial), sim:, tcp:HOST:PORT");
  EXPECT_EQ(checkRobotAddress("ttyUSB0", all),
            "expected one of /dev/ttyS0, /dev/ttyUSB0 (serial), sim:, tcp:HOST:PORT");
  // The real drivers alone do not know the stand-in.
  EXPECT_EQ(checkRobotAddress("sim:", realDevices()),
            "expected one of /dev/ttyS0, /dev/ttyUSB0 (serial), tcp:HOST:PORT");
}

TEST(Devices, CameraAddressFormsAreCheckedWithoutOpening) {
  const DeviceRegistry all = allDevices();
  EXPECT_EQ(checkCameraAddress("foo:bar", all),
            "unknown camera scheme 'foo' (known: aravis:ID-OR-IP, replay:RECORDING-DIR, sim:WORLD, v4l2:/dev/videoN)");
  EXPECT_NE(checkCameraAddress("nocolon", all).find("expected scheme:target"), std::string::npos);
  EXPECT_EQ(checkCameraAddress("aravis:192.168.1.10", all), "");
  EXPECT_NE(checkCameraAddress("aravis:", all).find("expected aravis:ID-OR-IP"), std::string::npos);
  EXPECT_NE(checkCameraAddress("aravis:cam?fps=abc", all).find("fps"), std::string::npos);
  EXPECT_EQ(checkCameraAddress("v4l2:/dev/videoNOPE", all), "/dev/videoNOPE: no such device on this machine");
  EXPECT_EQ(checkCameraAddress("replay:/nonexistent", all), "/nonexistent: no recording there (no recording.yaml)");
  EXPECT_EQ(checkCameraAddress("sim:corridor", all), "");
  EXPECT_NE(checkCameraAddress("sim:atlantis", all).find("world 'atlantis': no such file"), std::string::npos);
  EXPECT_EQ(checkCameraAddress("sim:corridor", realDevices()).rfind("unknown camera scheme 'sim'", 0), 0u);
}

class CheckConfigFile : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    path_ = (fs::temp_directory_path() / ("linenav-check-" + std::to_string(::getpid()) + ".yaml")).string();
    std::ofstream(path_) << text;
    return path_;
  }
  std::string errorOf(const std::string& text) {
    const std::string file = write(text);
    try {
      (void)checkConfigFile(file, allDevices());
    } catch (const core::ConfigError& e) {
      const std::string what = e.what();
      return what.rfind(file, 0) == 0 ? "FILE" + what.substr(file.size()) : what;
    }
    return "no error";
  }
  void TearDown() override { fs::remove(path_); }
  std::string path_;
};

TEST_F(CheckConfigFile, ABadAddressIsRefusedNamingFileLineAndKey) {
  EXPECT_EQ(errorOf("camera:\n  fps: 30\n  uri: \"foo:bar\"\n"),
            "FILE:3: camera.uri = foo:bar: unknown camera scheme 'foo' (known: aravis:ID-OR-IP, "
            "replay:RECORDING-DIR, sim:WORLD, v4l2:/dev/videoN)");
  EXPECT_EQ(errorOf("camera: {uri: \"sim:room\"}\nrobot:\n  port: /dev/ttyNOPE\n"),
            "FILE:3: robot.port = /dev/ttyNOPE: no such device on this machine");
  EXPECT_EQ(errorOf("camera: {uri: \"sim:room\"}\nrobot: {port: \"sim:\"}\ngamepad: {device: \"usb:12\"}\n"),
            "FILE:3: gamepad.device = usb:12: gamepad address 'usb:12': expected usb:VID:PID (4 hex digits each) or "
            "usb:auto");
  EXPECT_EQ(errorOf("camera: {uri: \"aravis:10.0.0.2\"}\nrobot: {port: \"sim:\"}\n"), "no error");
}

TEST_F(CheckConfigFile, RulesTheDaemonMeetsOnlyWhenItStartsAreCheckedToo) {
  EXPECT_EQ(
      errorOf("camera: {uri: \"aravis:10.0.0.2\"}\nrobot: {port: \"tcp:localhost:8101\"}\nteach:\n  driver: path\n"),
      "FILE:4: teach.driver = path: drives the simulated world's path: needs robot.port = sim: and "
      "camera.uri = sim:WORLD");
  EXPECT_EQ(errorOf("robot:\n  command_period_s: 0.2\n  link_timeout_s: 0.2\n"),
            "FILE:3: robot.link_timeout_s: 0.2 s must be longer than robot.command_period_s (0.2 s)");
  EXPECT_EQ(errorOf("camera: {uri: \"sim:room\", calibration: /nonexistent.yaml}\n"),
            "FILE:1: camera.calibration = /nonexistent.yaml: no such file");
}

TEST(Devices, TheShippedSimulatedConfigPassesTheCheck) {
  // Tests run from the source root (see linenav_add_gtest).
  EXPECT_NO_THROW((void)checkConfigFile("conf/linenavd-sim.yaml", allDevices()));
}

TEST(Devices, ASimulatedSetOpensConnectedAndStartedWithItsTeachDriver) {
  core::DaemonConfig config = core::parseConfig(
      "camera: {uri: \"sim:room\", fps: 30}\nrobot: {port: \"sim:\"}\nteach: {driver: path}\n", "t.yaml");
  Devices d = openDevices(config, allDevices());
  ASSERT_TRUE(d.robot && d.camera && d.simulation);
  EXPECT_EQ(d.robot->state().link, pioneer::LinkState::kConnected);
  EXPECT_EQ(d.simulation->world(), "room");
  ASSERT_TRUE(d.simulation->truePose().has_value());
  sim::SimulatedPioneer* pioneer = simulatedPioneer(d.simulation.get());
  ASSERT_NE(pioneer, nullptr);
  // The robot stands at the path's start and the camera renders from where it stands.
  cv::Mat frame;
  const camera::GrabResult r = d.camera->grab(frame, std::chrono::seconds(2));
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r.ground_truth.has_value());
  EXPECT_NEAR(r.ground_truth->x, d.simulation->truePose()->x, 1e-6);
  EXPECT_NEAR(r.ground_truth->y, d.simulation->truePose()->y, 1e-6);
  // The scripted driver steers along the path from the true pose.
  ASSERT_TRUE(static_cast<bool>(d.teach)) << d.teach_problem;
  const std::optional<core::VelocityCommand> c = d.teach(core::now());
  ASSERT_TRUE(c.has_value());
  EXPECT_GT(c->v, 0.0);
  EXPECT_EQ(d.recording.source, "sim:room");
  EXPECT_EQ(d.recording.world, "room");
  EXPECT_GT(d.recording.camera_height, 0.0);
}

TEST(Devices, ASetNoOneCanDriveSaysWhyAndABadAddressNamesItsKey) {
  const core::DaemonConfig config =
      core::parseConfig("camera: {uri: \"sim:room\"}\nrobot: {port: \"sim:\"}\n", "t.yaml");  // gamepad driver
  Devices d = openDevices(config, allDevices());
  EXPECT_FALSE(static_cast<bool>(d.teach));
  EXPECT_EQ(d.teach_problem, "teach.driver = gamepad but gamepad.device is empty: no one could drive the robot");
  const core::DaemonConfig bad =
      core::parseConfig("camera: {uri: \"sim:room\"}\nrobot: {port: \"/dev/ttyNOPE\"}\n", "b");
  try {
    (void)openDevices(bad, allDevices());
    FAIL() << "expected DeviceError";
  } catch (const DeviceError& e) {
    EXPECT_STREQ(e.what(), "robot.port = /dev/ttyNOPE: no such device on this machine");
  }
}

}  // namespace
}  // namespace linenav::devices
