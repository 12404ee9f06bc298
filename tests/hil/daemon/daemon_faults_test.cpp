// SPDX-License-Identifier: MIT
// Fault injection on the bench (issue #7, "Done when"): the threaded daemon repeats the
// room's taught path; while the robot drives, one fault is injected and the time from the
// fault to zero velocity or E_STOP is measured on the simulated robot's side (the receive
// times of the commands it got), then the latched reason is read from the status JSON.
// Bound: one deadline (pipeline.deadline_s, 167 ms) + 20 ms after the fault is detectable.
// DaemonFaults runs the bench's short timeouts (a link loss detectable after 120 ms, a stall
// after 350 ms); DaemonFaultsShipped the timeouts of conf/linenavd.yaml, where a link loss
// is detectable only after robot.link_timeout_s and a loss of localization after
// navigation.lost_after_frames poor frames (issue 16, point 6).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>

#include "bench.hpp"
#include "linenav/drivers/camera/recording.hpp"

namespace linenav::bench {
namespace {

using namespace std::chrono_literals;

constexpr double kMarginMs = 20.0;

// A bench with the daemon repeating the room map and the robot driving at speed.
std::unique_ptr<Bench> drivingBench(const std::string& name, const BenchOptions& o = {}) {
  const TaughtMap& m = taughtMap("room");
  auto b = std::make_unique<Bench>(name, o);
  b->daemon->startRepeat(m.dir);
  const bool moving = waitFor(
      [&] {
        const nlohmann::json s = b->statusJson();
        return s.at("nav_state") == "navigating" && b->sim().truth().velocity.v > 0.1;
      },
      20s);
  EXPECT_TRUE(moving) << "the robot never drove: " << b->statusJson().dump();
  std::this_thread::sleep_for(300ms);  // steady state
  return b;
}

void report(const std::string& fault, const std::optional<WireStop>& stop, const std::string& reason,
            double detectable_ms = 0.0) {
  std::printf(
      "[hil] %-23s -> %-13s on the wire after %6.1f ms (%6.1f ms after detectable at %5.1f ms); latched "
      "reason: %s\n",
      fault.c_str(), stop ? stop->what.c_str() : "nothing", stop ? stop->ms : -1.0,
      stop ? stop->ms - detectable_ms : -1.0, detectable_ms, reason.c_str());
  ::testing::Test::RecordProperty(fault + "_ms", stop ? std::to_string(stop->ms) : "none");
}

std::string latchedReason(Bench& b, core::Duration wait) {
  std::string reason = "none";
  (void)waitFor(
      [&] {
        const nlohmann::json s = b.statusJson();
        if (!s.at("estop").get<bool>()) return false;
        reason = s.at("estop_reason").get<std::string>();
        return true;
      },
      wait);
  return reason;
}

// What every injected fault must end in: the robot stopped on the wire within one deadline
// + the margin after the injection, and the stop latched with `expected`.
void expectStoppedWithinTheDeadlineAndLatched(const std::string& bench, const std::string& fault,
                                              const std::function<void(Bench&)>& inject, const std::string& expected,
                                              core::Duration latch_wait = 2s) {
  auto b = drivingBench(bench);
  const core::Timestamp t0 = core::now();
  inject(*b);
  const auto stop = firstStopAfter(b->sim(), t0, 2s);
  const std::string reason = latchedReason(*b, latch_wait);
  report(fault, stop, reason);
  ASSERT_TRUE(stop.has_value());
  EXPECT_LE(stop->ms, b->deadlineMs() + kMarginMs);
  EXPECT_EQ(reason, expected);
}

TEST(DaemonFaults, StageStalling500msStopsTheRobotWithinTheDeadlineAndLatchesStageStall) {
  expectStoppedWithinTheDeadlineAndLatched(
      "stall", "stage stall 500 ms", [](Bench& b) { b.daemon->injectStall(500ms); }, "stage_stall");
}

TEST(DaemonFaults, CameraThatStopsDeliveringStopsTheRobotAndLatchesCameraLost) {
  expectStoppedWithinTheDeadlineAndLatched(
      "camera", "camera silent", [](Bench& b) { b.camera->setMode(FaultyCamera::Mode::silent); }, "camera_lost", 3s);
}

TEST(DaemonFaults, RobotLinkDropStopsTheRobotAndLatchesRobotLinkLost) {
  // Nothing from the robot reaches the host any more.
  expectStoppedWithinTheDeadlineAndLatched(
      "link", "robot link drop", [](Bench& b) { b.sim().setByteDropProbability(1.0); }, "robot_link_lost");
}

TEST(DaemonFaults, BlankSceneLosesLocalizationStopsTheRobotAndLatchesLocalizationLost) {
  expectStoppedWithinTheDeadlineAndLatched(
      "lost", "localization loss", [](Bench& b) { b.camera->setMode(FaultyCamera::Mode::blank); }, "localization_lost");
}

// A loss that initial localization regains within pipeline.lost_latch_s (1 s) stops the
// robot as fast as a lasting one but does not latch: the robot drives on, as the offline loop
// does after a loss.
TEST(DaemonFaults, BriefLossStopsTheRobotWithinTheDeadlineAndDrivesOnWithoutLatching) {
  auto b = drivingBench("brief-loss");
  const core::Timestamp t0 = core::now();
  b->camera->setMode(FaultyCamera::Mode::blank);
  const auto stop = firstStopAfter(b->sim(), t0, 1s);
  // Blank until the navigator has declared the loss (3 poor frames, 100 ms at 30 fps).
  ASSERT_TRUE(waitFor([&] { return b->statusJson().at("nav_state") == "lost"; }, 1s));
  b->camera->setMode(FaultyCamera::Mode::normal);
  const bool drives_on = waitFor(
      [&] {
        const nlohmann::json s = b->statusJson();
        return s.at("nav_state") == "navigating" && b->sim().truth().velocity.v > 0.05;
      },
      5s);
  const nlohmann::json s = b->statusJson();
  report("brief localization loss", stop, s.at("estop").get<bool>() ? s.at("estop_reason").get<std::string>() : "none");
  ASSERT_TRUE(stop.has_value());
  EXPECT_LE(stop->ms, b->deadlineMs() + kMarginMs);
  EXPECT_TRUE(drives_on) << s.dump();
  EXPECT_FALSE(s.at("estop").get<bool>()) << s.at("estop_detail");
  EXPECT_EQ(s.at("localization_losses").get<int>(), 1);
}

TEST(DaemonFaults, LinenavctlEstopThroughTheSocketSendsEstopAndLatchesOperatorRequest) {
  auto b = drivingBench("estop");
  const std::string ctl = std::string(LINENAVCTL) + " --socket " + b->config.status.socket;
  const core::Timestamp t0 = core::now();  // before the client process even starts
  ASSERT_EQ(std::system((ctl + " estop > /dev/null").c_str()), 0);
  const auto stop = firstStopAfter(b->sim(), t0, 2s);
  // The reason as `linenavctl status --json` prints it.
  const std::string out = (b->dir / "status.json").string();
  ASSERT_EQ(std::system((ctl + " status --json > " + out).c_str()), 0);
  std::ifstream in(out);
  const nlohmann::json s = nlohmann::json::parse(in);
  const std::string reason = s.at("estop").get<bool>() ? s.at("estop_reason").get<std::string>() : "none";
  report("linenavctl estop", stop, reason);
  ASSERT_TRUE(stop.has_value());
  EXPECT_EQ(stop->what, "E_STOP");
  EXPECT_LE(stop->ms, b->deadlineMs() + kMarginMs);
  EXPECT_EQ(reason, "operator_request");
  EXPECT_LT(b->sim().truth().velocity.v, 1e-9) << "E_STOP halts the wheels at once";
}

BenchOptions shipped() {
  BenchOptions o;
  o.shipped_timing = true;
  return o;
}

TEST(DaemonFaultsShipped, StageStallingBeyondStallSStopsTheRobotWithinTheDeadlineAndLatchesStageStall) {
  auto b = drivingBench("stall-shipped", shipped());
  const core::Timestamp t0 = core::now();
  b->daemon->injectStall(core::fromSeconds(b->config.pipeline.stall_s + 0.3));
  // No fresh command: the watchdog's hold is due one deadline after the last frame's capture.
  const auto stop = firstStopAfter(b->sim(), t0, 2s);
  const std::string reason = latchedReason(*b, 3s);
  report("shipped: stall", stop, reason);
  ASSERT_TRUE(stop.has_value());
  EXPECT_LE(stop->ms, b->deadlineMs() + kMarginMs);
  EXPECT_EQ(reason, "stage_stall");
}

TEST(DaemonFaultsShipped, CameraThatStopsDeliveringStopsTheRobotAndLatchesCameraLost) {
  auto b = drivingBench("camera-shipped", shipped());
  const core::Timestamp t0 = core::now();
  b->camera->setMode(FaultyCamera::Mode::silent);
  const auto stop = firstStopAfter(b->sim(), t0, 2s);
  const std::string reason = latchedReason(*b, 3s);
  report("shipped: camera silent", stop, reason);
  ASSERT_TRUE(stop.has_value());
  EXPECT_LE(stop->ms, b->deadlineMs() + kMarginMs);
  EXPECT_EQ(reason, "camera_lost");
}

TEST(DaemonFaultsShipped, RobotLinkDropStopsTheRobotOneDeadlineAfterTheLinkTimeout) {
  auto b = drivingBench("link-shipped", shipped());
  const core::Timestamp t0 = core::now();
  b->sim().setByteDropProbability(1.0);
  // Detectable once no SIP came for link_timeout_s after the last one the host received
  // (up to a SIP period, 100 ms, before t0).
  const core::Timestamp last_sip = b->daemon->robot().state().sip_time;
  const double detectable_ms = core::toSeconds(last_sip - t0) * 1000.0 + b->config.robot.link_timeout_s * 1000.0;
  const auto stop = firstStopAfter(b->sim(), t0, 3s);
  const std::string reason = latchedReason(*b, 3s);
  report("shipped: robot link drop", stop, reason, detectable_ms);
  ASSERT_TRUE(stop.has_value());
  EXPECT_LE(stop->ms, detectable_ms + b->deadlineMs() + kMarginMs);
  EXPECT_EQ(reason, "robot_link_lost");
}

TEST(DaemonFaultsShipped, BlankSceneStopsTheRobotOneDeadlineAfterTheLossIsDeclared) {
  auto b = drivingBench("lost-shipped", shipped());
  const core::Timestamp t0 = core::now();
  b->camera->setMode(FaultyCamera::Mode::blank);
  // Detectable once navigation.lost_after_frames poor frames in a row have been seen.
  const double detectable_ms = 1000.0 * b->config.navigation.lost_after_frames / b->config.camera.fps;
  const auto stop = firstStopAfter(b->sim(), t0, 3s);
  const std::string reason = latchedReason(*b, 4s);
  report("shipped: localization loss", stop, reason, detectable_ms);
  ASSERT_TRUE(stop.has_value());
  EXPECT_LE(stop->ms, detectable_ms + b->deadlineMs() + kMarginMs);
  EXPECT_EQ(reason, "localization_lost");
}

TEST(DaemonLatch, EstopSurvivesARestartAndOnlyReleaseClearsIt) {
  const fs::path state = tempDir("latch-state");
  {
    Bench b("latch1", {}, state);
    EXPECT_TRUE(b.daemon->estop("test: operator pressed e-stop"));
    // The robot is stopped at once; the supervisor records the latch within milliseconds.
    EXPECT_TRUE(waitFor([&] { return fs::exists(state / "estop.json"); }, 1s));
  }
  Bench b("latch2", {}, state);
  const nlohmann::json s = b.statusJson();
  EXPECT_TRUE(s.at("estop").get<bool>());
  EXPECT_EQ(s.at("estop_reason"), "operator_request");
  EXPECT_NE(s.at("estop_detail").get<std::string>().find("before the daemon started"), std::string::npos);
  // A latched daemon starts no mode, and the robot's motors stay off.
  const nlohmann::json refused =
      b.daemon->handle({{"cmd", "teach"}, {"dir", (b.dir / "rec").string()}}, pipeline::Peer{});
  EXPECT_FALSE(refused.at("ok").get<bool>());
  EXPECT_NE(refused.at("error").get<std::string>().find("emergency stop latched"), std::string::npos);
  EXPECT_TRUE(waitFor([&] { return !b.sim().truth().motors_enabled; }, 1s));
  EXPECT_TRUE(b.daemon->release());
  EXPECT_FALSE(fs::exists(state / "estop.json"));
  EXPECT_FALSE(b.statusJson().at("estop").get<bool>());
  // Released, the robot stays stopped with its motors off until a motion command.
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE(b.sim().truth().motors_enabled);
  EXPECT_EQ(b.sim().truth().velocity.v, 0.0);
  fs::remove_all(state);
}

TEST(DaemonTeach, LinenavctlTeachRecordsTheScriptedDriveAndIdleFinishesTheRecording) {
  Bench b("teach");
  const std::string ctl = std::string(LINENAVCTL) + " --socket " + b.config.status.socket;
  const fs::path rec = b.dir / "rec";
  ASSERT_EQ(std::system((ctl + " teach " + rec.string() + " > /dev/null").c_str()), 0);
  EXPECT_EQ(b.statusJson().at("mode"), "teach");
  EXPECT_TRUE(fs::exists(rec / pipeline::kPartialHeader));
  std::this_thread::sleep_for(3s);
  const double moved = b.sim().truth().pose.x - sim::Path(sim::loadWorld(sim::findWorld("room")).path.waypoints).start().x;
  ASSERT_EQ(std::system((ctl + " idle > /dev/null").c_str()), 0);
  EXPECT_EQ(b.statusJson().at("mode"), "idle");
  const camera::RecordingReader r(rec.string());
  ASSERT_GE(r.size(), 25U);  // 10 Hz for at least the 3 s between the two commands
  // The rate from the recording's own capture times: how long the `idle` command takes to
  // arrive depends on the host's load, the spacing of the recorded frames does not.
  const double span_s = static_cast<double>(r.rows().back().capture_ns - r.rows().front().capture_ns) * 1e-9;
  const double rate_hz = static_cast<double>(r.size() - 1) / span_s;
  std::printf("[hil] teach: %zu frames over %.2f s = %.2f Hz at teach.record_hz = %.0f, robot drove %.2f m\n",
              r.size(), span_s, rate_hz, b.config.teach.record_hz, moved);
  EXPECT_NEAR(rate_hz, b.config.teach.record_hz, 0.15 * b.config.teach.record_hz);
  EXPECT_GT(moved, 0.3) << "the scripted driver drove the robot along the path";
  ASSERT_TRUE(r.rows().back().ground_truth.has_value());
  EXPECT_GT(r.rows().back().odometry.x, 0.3) << "odometry from the robot's SIPs";
  EXPECT_FALSE(fs::exists(rec / pipeline::kPartialHeader));
}

}  // namespace
}  // namespace linenav::bench
