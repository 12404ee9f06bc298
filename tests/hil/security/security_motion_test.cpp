// SPDX-License-Identifier: MIT
// Nothing but an operator's command moves the robot (issue 16): after an estop and a release,
// with a map preloaded from the config, after a kill -9 mid-repeat. The real linenavd on the
// simulated bench; what the wheels did is the simulator's ground truth. Also the fixture
// that teaches the room map these tests and the daemon's fault tests repeat.
#include <gtest/gtest.h>

#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"
#include "security_support.hpp"

namespace linenav::security {
namespace {

using namespace std::chrono_literals;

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

}  // namespace
}  // namespace linenav::security
