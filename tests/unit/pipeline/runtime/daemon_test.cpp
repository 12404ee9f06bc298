// SPDX-License-Identifier: MIT
// The daemon in-process on the simulated devices (robot sim: behind the real ARCOS driver,
// camera sim:room), without a map: estops from many threads racing releases, a crash's armed
// marker coming back as an unclean_restart latch, release leaving the motors off, and the
// confinement of teach and repeat paths. Labelled concurrency: TSan runs it in CI.
#include "linenav/pipeline/runtime/daemon.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "linenav/drivers/devices/simulated.hpp"

namespace linenav::pipeline {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ln-daemon-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

core::DaemonConfig configFor(const fs::path& dir, const std::string& access = "") {
  const std::string yaml =
      "camera: {uri: \"sim:room\", fps: 30}\nrobot: {port: \"sim:\"}\n"
      "pipeline: {lock_memory: false}\nstatus: {socket: \"" +
      (dir / "ctl.sock").string() + "\"}\nstate: {dir: \"" + (dir / "state").string() +
      "\"}\nteach: {driver: path}\nlog: {sink: console, async: false, level: warn}\n" +
      (access.empty() ? "" : "access: " + access + "\n");
  return core::parseConfig(yaml, "daemon_test.yaml");
}

DaemonDevices openDevices(const core::DaemonConfig& config) {
  return devices::openDevices(config, devices::allDevices());
}

template <typename Pred>
bool waitFor(Pred pred, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return pred();
}

TEST(Daemon, EstopsFromManyThreadsRacingReleasesEndLatchedWithTheirReason) {
  const fs::path dir = tempDir("race");
  const core::DaemonConfig config = configFor(dir);
  Daemon d(config, openDevices(config));
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  for (int i = 0; i < 3; ++i) {
    threads.emplace_back([&, i] {
      while (!stop) {
        (void)d.estop("thread " + std::to_string(i));
        std::this_thread::sleep_for(100us);
      }
    });
  }
  std::thread viewer([&] {
    while (!stop) {
      const StatusSnapshot s = d.status();
      EXPECT_EQ(s.estop, s.estop_reason != FaultReason::none);
    }
  });
  int released = 0;
  const auto until = std::chrono::steady_clock::now() + 600ms;
  while (std::chrono::steady_clock::now() < until) released += d.release() ? 1 : 0;
  stop = true;
  for (std::thread& t : threads) t.join();
  viewer.join();
  (void)d.release();
  EXPECT_FALSE(d.status().estop);
  EXPECT_TRUE(d.estop("last"));
  ASSERT_TRUE(waitFor([&] { return fs::exists(dir / "state" / "estop.json"); }, 1000ms));
  const StatusSnapshot s = d.status();
  EXPECT_GT(released, 0);
  EXPECT_TRUE(s.estop);
  EXPECT_EQ(s.estop_reason, FaultReason::operator_request);
  EXPECT_EQ(s.estop_detail, "last");
  EXPECT_FALSE(s.estop_date.empty());
  fs::remove_all(dir);
}

TEST(Daemon, AnArmedMarkerLeftByACrashStartsLatchedWithTheMotorsOff) {
  const fs::path dir = tempDir("armed");
  fs::create_directories(dir / "state");
  std::ofstream(dir / "state" / "armed.json")
      << "{\"motion\": \"repeat /maps/hall\", \"date\": \"2024-01-01T00:00:00Z\"}\n";
  const core::DaemonConfig config = configFor(dir);
  DaemonDevices devices = openDevices(config);
  sim::SimulatedPioneer* simulator = devices::simulatedPioneer(devices.simulation.get());
  ASSERT_NE(simulator, nullptr);
  Daemon d(config, std::move(devices));
  const StatusSnapshot s = d.status();
  EXPECT_TRUE(s.estop);
  EXPECT_EQ(s.estop_reason, FaultReason::unclean_restart);
  EXPECT_NE(s.estop_detail.find("repeat /maps/hall since 2024-01-01T00:00:00Z"), std::string::npos) << s.estop_detail;
  EXPECT_TRUE(fs::exists(dir / "state" / "estop.json"));
  EXPECT_FALSE(fs::exists(dir / "state" / "armed.json"));
  EXPECT_TRUE(waitFor([&] { return simulator->truth().estops > 0; }, 1000ms));
  EXPECT_FALSE(simulator->truth().motors_enabled);
  EXPECT_THROW(d.startTeach((dir / "rec").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST(Daemon, ReleaseLeavesTheRobotStoppedWithItsMotorsOff) {
  const fs::path dir = tempDir("release");
  const core::DaemonConfig config = configFor(dir);
  DaemonDevices devices = openDevices(config);
  sim::SimulatedPioneer* simulator = devices::simulatedPioneer(devices.simulation.get());
  ASSERT_NE(simulator, nullptr);
  Daemon d(config, std::move(devices));
  EXPECT_TRUE(d.estop("test"));
  ASSERT_TRUE(waitFor([&] { return !simulator->truth().motors_enabled; }, 1000ms));
  EXPECT_TRUE(d.release());
  EXPECT_FALSE(d.release()) << "nothing left to release";
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE(simulator->truth().motors_enabled);
  EXPECT_EQ(simulator->truth().commanded.v, 0.0);
  EXPECT_EQ(d.mode(), RunMode::idle);
  EXPECT_FALSE(d.status().armed);
  fs::remove_all(dir);
}

TEST(Daemon, TeachAndRepeatPathsMustLieInsideTheRoots) {
  const fs::path dir = tempDir("roots");
  const core::DaemonConfig config = configFor(dir, "{path_roots: \"" + (dir / "maps").string() + "\"}");
  fs::create_directories(dir / "maps" / "hall");
  fs::create_symlink(dir, dir / "maps" / "up");
  Daemon d(config, openDevices(config));
  const AccessPolicy& a = d.access();
  EXPECT_EQ(a.confine((dir / "maps" / "hall").string(), true), fs::canonical(dir / "maps" / "hall").string());
  EXPECT_EQ(a.confine((dir / "maps" / "new-rec").string(), false), (fs::canonical(dir / "maps") / "new-rec").string());
  EXPECT_THROW((void)a.confine((dir / "maps" / "up" / "state").string(), true), std::runtime_error);
  EXPECT_THROW((void)a.confine((dir / "maps" / ".." / "state").string(), false), std::runtime_error);
  EXPECT_THROW((void)a.confine("maps/hall", true), std::runtime_error);
  EXPECT_THROW((void)a.confine((dir / "maps").string(), true), std::runtime_error) << "the root itself";
  const nlohmann::json r = d.handle({{"cmd", "teach"}, {"dir", "/etc/x"}}, Peer{});
  EXPECT_FALSE(r["ok"].get<bool>());
  EXPECT_NE(r["error"].get<std::string>().find("outside the directories"), std::string::npos) << r.dump();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace linenav::pipeline
