// SPDX-License-Identifier: MIT
// The obstacle governor through linenavd's real code path (issue 20 point 4): pipeline::Daemon
// repeating a map of a short corridor (tests/integration/worlds/sonar_corridor.yaml) with the
// simulated Pioneer on its pty behind the real ARCOS driver and the simulated camera at
// 30 fps, in real time, the bench of the daemon_loop tests (tests/hil/daemon/bench.hpp).
//
// One repeat, in phases, so that one teach and one initial localization serve them all:
//   1. a person steps into the path 1.6 m ahead of the robot (their box heard by the
//      simulated sonar and closing the bumpers; the rendered camera does not show them);
//      the robot stops with >= 0.3 m between its body and the person, on ground truth;
//   2. the person stands still for 60 s: the robot waits, and the status (over the
//      control socket) says blocked by an obstacle, with the sonar and its range;
//   3. the person steps up against the front bumper: the status says bumper;
//   4. the person leaves: the robot resumes after the configured delay;
//   5. the sonar report garbage for 3 s: no crash, no latch, the bad readings counted;
//   6. the sonar fall silent: the governor stops the robot after obstacle.silent_timeout_s,
//      and the robot goes on when they come back;
//   7. the repeat completes at the end of the map.
// The figures (clearance, stop and resume times) are printed on one line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../../hil/daemon/bench.hpp"
#include "linenav/pipeline/runtime/obstacle_stage.hpp"
#include "linenav/pipeline/runtime/run_log.hpp"

namespace linenav::bench {
namespace {

using namespace std::chrono_literals;

// tests/integration/worlds/sonar_corridor.yaml, found by name (sim::findWorld looks in
// LINENAV_WORLDS first; the tests run from the source root).
const std::string kWorld = "sonar_corridor";

// A person seen from above: 0.4 m deep, 0.5 m wide, centred on (x, y).
std::vector<sim::Segment2> person(double x, double y) {
  sim::BoxDesc b;
  b.id = "p1";
  b.kind = "person";
  b.center = {x, y};
  b.size = {0.4, 0.5, 1.7};
  return sim::boxSegments(b);
}

double seconds(core::Timestamp since) {
  return core::toSeconds(core::now() - since);
}

struct Sample {
  sim::SimTruth truth;
  pipeline::StatusSnapshot status;
};

TEST(ObstacleDaemon, StopsForAPersonWaitsResumesAndSurvivesBadSonar) {
  ::setenv("LINENAV_WORLDS", "tests/integration/worlds", 1);
  const TaughtMap& m = taughtMap(kWorld);
  const sim::WorldDesc world = sim::loadWorld(sim::findWorld(kWorld));
  const sim::Scene scene = sim::buildScene(world);
  BenchOptions o;
  o.world = kWorld;
  o.lost_after_frames = 10;  // the config default
  o.tight_timing = false;    // the config's robot link and stall timings
  Bench b("obstacle", o);
  const core::ObstacleConfig& oc = b.config.obstacle;
  ASSERT_TRUE(oc.enabled) << "the shipped default";
  b.daemon->startRepeat(m.dir);
  const core::Timestamp t0 = core::now();
  const sim::Footprint body;
  std::optional<sim::Collision> collision;

  // Polls the robot's truth (every 20 ms) and the daemon's status (every 100 ms) until
  // `done` or the time limit; false on a latch or the limit.
  Sample last;
  int polls = 0;
  const auto runUntil = [&](auto done, double limit_s, const char* what) {
    const core::Timestamp start = core::now();
    while (seconds(start) < limit_s) {
      last.truth = b.sim().truth();
      if (!collision) collision = sim::checkCollision(scene, last.truth.pose, body);
      if (polls++ % 5 == 0) last.status = b.daemon->status();
      if (last.status.estop) {
        ADD_FAILURE() << what << ": latched " << pipeline::toString(last.status.estop_reason) << " ("
                      << last.status.estop_detail << ")";
        return false;
      }
      if (done(last)) return true;
      std::this_thread::sleep_for(20ms);
    }
    ADD_FAILURE() << what << ": not within " << limit_s << " s (x " << last.truth.pose.x << ", v "
                  << last.truth.velocity.v << ", obstacle " << toString(last.status.obstacle.state) << "/"
                  << toString(last.status.obstacle.reason) << ")";
    return false;
  };
  const auto refresh = [&] { last.status = b.daemon->status(); };

  // 1. Driving on the taught path, the person steps in 1.6 m ahead of the rotation centre:
  //    1.19 m of free way between the robot's front and theirs.
  ASSERT_TRUE(
      runUntil([](const Sample& s) { return s.truth.pose.x > 1.5 && s.truth.velocity.v > 0.1; }, 60.0, "driving off"));
  const double person_x = last.truth.pose.x + 1.6;
  std::vector<sim::Segment2> p = person(person_x, 0.0);
  b.sim().setDynamicObstacles(p);
  const core::Timestamp appeared = core::now();
  double min_clearance = 1e9;
  bool slowed = false;
  ASSERT_TRUE(runUntil(
      [&](const Sample& s) {
        min_clearance = std::min(min_clearance, sim::clearance(sim::Scene{}, s.truth.pose, body, p));
        slowed = slowed || s.status.obstacle.state == core::ObstacleState::slowing;
        return std::abs(s.truth.velocity.v) < 1e-3 && s.status.obstacle.state == core::ObstacleState::blocked;
      },
      20.0, "stopping for the person"));
  const double stop_s = seconds(appeared);
  const core::Timestamp stopped = core::now();
  refresh();
  const pipeline::ObstacleStatusView at_stop = last.status.obstacle;
  EXPECT_EQ(at_stop.reason, core::BlockReason::obstacle);
  EXPECT_GE(at_stop.transducer, 2) << "a front sonar looking ahead";
  EXPECT_LE(at_stop.transducer, 5);
  EXPECT_TRUE(slowed) << "slowed down before stopping";

  // 2. The person stands still for 60 s; the robot waits and says why.
  int checks = 0;
  int blocked_checks = 0;
  double max_v_waiting = 0.0;
  std::string text;
  ASSERT_TRUE(runUntil(
      [&](const Sample& s) {
        min_clearance = std::min(min_clearance, sim::clearance(sim::Scene{}, s.truth.pose, body, p));
        max_v_waiting = std::max(max_v_waiting, std::abs(s.truth.velocity.v));
        if (polls % 50 == 0) {  // once a second, as an operator would: over the socket
          const pipeline::StatusSnapshot st = pipeline::fromJson(b.statusJson());
          ++checks;
          if (st.obstacle.state == core::ObstacleState::blocked && st.obstacle.reason == core::BlockReason::obstacle &&
              st.obstacle.transducer >= 0 && st.obstacle.nearest_range_m > 0.0 && st.obstacle.nearest_range_m < 1.0) {
            ++blocked_checks;
          }
          text = pipeline::toText(st);
        }
        return seconds(stopped) >= 60.0;
      },
      70.0, "standing 60 s"));
  refresh();
  EXPECT_EQ(blocked_checks, checks) << "every status while the person stood said blocked by an obstacle";
  EXPECT_GE(checks, 50);
  EXPECT_LT(max_v_waiting, 0.005) << "the robot waited";
  const double waited_s = last.status.obstacle.blocked_s;
  EXPECT_GE(waited_s, 59.0);
  EXPECT_NE(text.find("BLOCKED: obstacle"), std::string::npos) << text;
  EXPECT_EQ(last.status.nav_state, core::NavState::navigating);

  // 3. The person steps up against the front bumper.
  p = person(last.truth.pose.x + body.front + 0.2 + 0.005, 0.0);
  b.sim().setDynamicObstacles(p);
  ASSERT_TRUE(runUntil(
      [](const Sample& s) {
        return s.status.robot.front_bumpers != 0 && s.status.obstacle.reason == core::BlockReason::bumper;
      },
      3.0, "the bumper"));
  EXPECT_NE(last.truth.front_bumpers, 0);
  EXPECT_EQ(last.truth.rear_bumpers, 0);

  // 4. The person leaves.
  b.sim().setDynamicObstacles({});
  const core::Timestamp left = core::now();
  ASSERT_TRUE(runUntil([](const Sample& s) { return s.truth.velocity.v > 0.02; }, 10.0, "resuming"));
  const double resume_s = seconds(left);
  EXPECT_GE(resume_s, oc.resume_delay_s) << "resumed only after the way was clear for resume_delay_s";
  const double x_resumed = last.truth.pose.x;

  // 5. Garbage sonar for 3 s while driving: counted, survived.
  ASSERT_TRUE(runUntil([&](const Sample& s) { return s.truth.pose.x > x_resumed + 0.6; }, 20.0, "driving on"));
  refresh();
  const std::uint64_t malformed_before = last.status.robot.malformed_sonar;
  b.sim().setSonarFault(sim::SonarFault::kGarbage);
  const core::Timestamp garbage_start = core::now();
  while (seconds(garbage_start) < 3.0) {
    last.truth = b.sim().truth();
    if (!collision) collision = sim::checkCollision(scene, last.truth.pose, body);
    std::this_thread::sleep_for(20ms);
  }
  b.sim().setSonarFault(sim::SonarFault::kNone);
  refresh();
  const std::uint64_t malformed = last.status.robot.malformed_sonar - malformed_before;
  EXPECT_GT(malformed, 10u) << "readings for sonar the robot does not have are dropped and counted";
  EXPECT_FALSE(last.status.estop);
  EXPECT_TRUE(last.status.robot.link_ok);
  EXPECT_EQ(last.status.mode, pipeline::RunMode::repeat);

  // 6. Silent sonar while driving: stopped after silent_timeout_s.
  ASSERT_TRUE(runUntil(
      [](const Sample& s) {
        return s.truth.velocity.v > 0.05 && s.status.obstacle.state != core::ObstacleState::blocked;
      },
      15.0, "moving again after the garbage"));
  b.sim().setSonarFault(sim::SonarFault::kSilent);
  const core::Timestamp silenced = core::now();
  ASSERT_TRUE(runUntil([](const Sample& s) { return s.status.obstacle.reason == core::BlockReason::sonar_silent; }, 5.0,
                       "blocking for silent sonar"));
  const double silent_block_s = seconds(silenced);
  ASSERT_TRUE(
      runUntil([](const Sample& s) { return std::abs(s.truth.velocity.v) < 1e-3; }, 3.0, "stopping for silent sonar"));
  const double silent_stop_s = seconds(silenced);
  // Silence is counted from the last reading received, which came with a SIP up to one SIP
  // cycle (100 ms) before the fault was set here (measured once: 0.983 s for a 1 s timeout).
  EXPECT_GE(silent_block_s, oc.silent_timeout_s - 0.1) << "not before the timeout";
  std::this_thread::sleep_for(1s);
  refresh();
  EXPECT_EQ(last.status.obstacle.reason, core::BlockReason::sonar_silent);
  EXPECT_GE(last.status.obstacle.silent_blocks, 1u);
  EXPECT_LT(std::abs(b.sim().truth().velocity.v), 1e-3);
  b.sim().setSonarFault(sim::SonarFault::kNone);

  // 7. On to the end of the map.
  ASSERT_TRUE(
      runUntil([](const Sample& s) { return s.status.mode == pipeline::RunMode::idle; }, 90.0, "the end of the map"));
  refresh();
  const double remaining = m.reference.length() - m.reference.project({last.truth.pose.x, last.truth.pose.y}).along;
  std::printf(
      "[obstacle] person stepped in 1.6 m ahead: stopped %.2f s later, clearance %.3f m (ground truth, body to "
      "person), blocked %s at sonar %d, range %.2f m | waited %.1f s (status blocked_s) | resumed %.2f s after they "
      "left "
      "(resume_delay_s %.1f) | garbage: %llu readings dropped | silent sonar: blocked after %.2f s, stopped after "
      "%.2f s (silent_timeout_s %.1f) | ended '%s' %.2f m before the end | %.1f s in all\n",
      stop_s, min_clearance, toString(at_stop.reason), at_stop.transducer, at_stop.nearest_range_m, waited_s, resume_s,
      oc.resume_delay_s, static_cast<unsigned long long>(malformed), silent_block_s, silent_stop_s, oc.silent_timeout_s,
      last.status.last_event.c_str(), remaining, seconds(t0));
  EXPECT_GE(min_clearance, 0.3) << "body to person on ground truth";
  EXPECT_EQ(last.status.last_event, "repeat ended: end of map");
  EXPECT_LT(remaining, 0.5);
  EXPECT_FALSE(collision.has_value()) << "touched " << (collision ? collision->what : "");

  // The run log's trace carries the governor's state, and what was sent never exceeds what
  // the navigator asked for.
  const std::vector<fs::path> runs = pipeline::listRuns(b.dir / "state" / "runs");
  ASSERT_EQ(runs.size(), 1u);
  const pipeline::RunData run = pipeline::readRun(runs[0]);
  const std::vector<std::string> state = run.trace.text("obstacle");
  const std::vector<std::string> reason = run.trace.text("obstacle_reason");
  const std::vector<std::string> verdict = run.trace.text("verdict");
  const std::vector<double> v = run.trace.numbers("v");
  const std::vector<double> sent_v = run.trace.numbers("sent_v");
  int blocked_rows = 0;
  int bumper_rows = 0;
  int silent_rows = 0;
  int raised = 0;
  for (std::size_t i = 0; i < state.size(); ++i) {
    if (verdict[i] != "sent") continue;
    if (state[i] == "blocked") {
      ++blocked_rows;
      if (sent_v[i] != 0.0) ++raised;
    }
    bumper_rows += reason[i] == "bumper";
    silent_rows += reason[i] == "sonar_silent";
    if (sent_v[i] > std::max(v[i], 0.0) + 1e-9) ++raised;
  }
  EXPECT_GT(blocked_rows, 30 * 50) << "the minute's wait is in the trace";
  EXPECT_GT(bumper_rows, 0);
  EXPECT_GT(silent_rows, 0);
  EXPECT_EQ(raised, 0) << "sent above the navigator's command, or moving while blocked";
}

// The daemon refuses to start with the governor enabled on a robot model without sonar,
// naming the key; disabled, the same robot is accepted.
TEST(ObstacleDaemon, ARobotModelWithoutSonarIsRefusedNamingTheKey) {
  pioneer::ModelParams bare = pioneer::modelFor("Pioneer", "p3dx-sh");
  bare.sonar_count = 0;
  bare.sonar.clear();
  core::ObstacleConfig on;
  const std::optional<std::string> why = pipeline::obstacleRefusal(on, bare);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("obstacle.enabled"), std::string::npos) << *why;
  EXPECT_THROW((void)pipeline::makeObstacleGovernor(on, bare), std::invalid_argument);
  core::ObstacleConfig off;
  off.enabled = false;
  EXPECT_FALSE(pipeline::obstacleRefusal(off, bare).has_value());
  EXPECT_FALSE(pipeline::makeObstacleGovernor(off, bare).has_value());
  EXPECT_FALSE(pipeline::obstacleRefusal(on, pioneer::modelFor("Pioneer", "p3dx-sh")).has_value());
}

}  // namespace
}  // namespace linenav::bench
