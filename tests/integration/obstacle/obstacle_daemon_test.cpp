// SPDX-License-Identifier: MIT
// The obstacle governor through linenavd's real code path (issue 20 point 4): pipeline::Daemon
// repeating a map of a short corridor (tests/integration/worlds/sonar_corridor.yaml) with the
// simulated Pioneer on its pty behind the real ARCOS driver and the simulated camera at
// 30 fps, in real time, the bench of the daemon_loop tests (tests/hil/daemon/bench.hpp).
//
// One repeat, in phases, so that one teach and one initial localization serve them all:
//   1. a person steps into the path 1.6 m ahead of the robot (their box heard by the
//      simulated sonar, closing the bumpers and rendered in the camera's view, where it
//      hides the lines behind them); the robot stops with >= 0.3 m between its body and the
//      person, on ground truth;
//   2. the person stands still for 60 s: the robot waits, and the status (over the
//      control socket) says blocked by an obstacle, with the sonar and its range; when the
//      person hides enough of the view that localization is lost, the status says so
//      (lost_while_obstructed) and nothing latches (the loss-while-obstructed rule,
//      pipeline/runtime/obstacle_stage.hpp);
//   3. the person steps up against the front bumper (filling the view): the status says
//      bumper, and still nothing latches;
//   4. the person leaves: the robot resumes after the configured delay, and only once
//      localized again (no command above zero while the navigator is not navigating);
//   5. the sonar report garbage for 3 s: no crash, no latch, the bad readings counted;
//   6. the sonar fall silent: the governor stops the robot after obstacle.silent_timeout_s,
//      and the robot goes on when they come back;
//   7. the repeat completes at the end of the map.
// The figures (clearance, stop and resume times) are printed on one line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

// A person standing at (x, y): 0.4 m deep, 0.5 m wide, 1.7 m tall.
sim::BoxDesc person(double x, double y) {
  sim::BoxDesc b;
  b.id = "p1";
  b.kind = "person";
  b.texture = "person";
  b.center = {x, y};
  b.size = {0.4, 0.5, 1.7};
  return b;
}

// On a failure (or with LINENAV_KEEP_RUNS set), the run logs are copied out of the bench's
// directory before it is removed, for the trace (trace.csv: counts, commands, governor, end
// of route, ground truth per frame).
struct KeepRunsOnFailure {
  fs::path runs;
  ~KeepRunsOnFailure() {
    if (!::testing::Test::HasFailure() && std::getenv("LINENAV_KEEP_RUNS") == nullptr) return;
    const fs::path kept = fs::temp_directory_path() / ("linenav-obstacle-runs-" + std::to_string(::getpid()));
    std::error_code ec;
    fs::copy(runs, kept, fs::copy_options::recursive | fs::copy_options::overwrite_existing, ec);
    std::printf("[obstacle] run logs %s %s\n", ec ? "NOT kept:" : "kept in", ec ? ec.message().c_str() : kept.c_str());
  }
};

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
  const KeepRunsOnFailure keep{b.dir / "state" / "runs"};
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
  std::vector<sim::Segment2> p = sim::boxSegments(person(person_x, 0.0));
  b.sim().setPeople({person(person_x, 0.0)});
  const core::Timestamp appeared = core::now();
  double min_clearance = 1e9;
  bool slowed = false;
  ASSERT_TRUE(runUntil(
      [&](const Sample& s) {
        min_clearance = std::min(min_clearance, sim::clearance(sim::Scene{}, s.truth.pose, body, p));
        slowed = slowed || s.status.obstacle.state == core::ObstacleState::slowing;
        // Stopped by the governor before the person, or by the navigator when the person
        // hid the view (lost) with them in the way: either way stopped, and not latched.
        return std::abs(s.truth.velocity.v) < 1e-3 &&
               (s.status.obstacle.state == core::ObstacleState::blocked || s.status.lost_while_obstructed);
      },
      20.0, "stopping for the person"));
  const double stop_s = seconds(appeared);
  const core::Timestamp stopped = core::now();
  refresh();
  const pipeline::ObstacleStatusView at_stop = last.status.obstacle;
  const bool lost_at_stop = last.status.lost_while_obstructed;
  if (!lost_at_stop) {
    EXPECT_EQ(at_stop.reason, core::BlockReason::obstacle);
  }
  EXPECT_GE(at_stop.transducer, 2) << "a front sonar looking ahead";
  EXPECT_LE(at_stop.transducer, 5);
  EXPECT_TRUE(slowed) << "slowed down before stopping";

  // 2. The person stands still for 60 s; the robot waits and says why.
  int checks = 0;
  int blocked_checks = 0;
  int lost_checks = 0;  // of those, localization lost (the person hides the view)
  int lost_unexplained = 0;
  double max_v_waiting = 0.0;
  std::string text;
  std::string lost_text;
  ASSERT_TRUE(runUntil(
      [&](const Sample& s) {
        min_clearance = std::min(min_clearance, sim::clearance(sim::Scene{}, s.truth.pose, body, p));
        max_v_waiting = std::max(max_v_waiting, std::abs(s.truth.velocity.v));
        if (polls % 50 == 0) {  // once a second, as an operator would: over the socket
          const pipeline::StatusSnapshot st = pipeline::fromJson(b.statusJson());
          ++checks;
          // Why it waits: blocked by the person, or lost with the person in the way.
          const bool blocked =
              st.obstacle.state == core::ObstacleState::blocked && st.obstacle.reason == core::BlockReason::obstacle;
          if ((blocked || st.lost_while_obstructed) && st.obstacle.transducer >= 0 &&
              st.obstacle.nearest_range_m > 0.0 && st.obstacle.nearest_range_m < 1.6) {
            ++blocked_checks;
          }
          text = pipeline::toText(st);
          if (st.nav_state == core::NavState::lost) {
            ++lost_checks;
            if (!st.lost_while_obstructed) ++lost_unexplained;
            lost_text = text;
          }
        }
        return seconds(stopped) >= 60.0;
      },
      70.0, "standing 60 s"));
  refresh();
  EXPECT_EQ(blocked_checks, checks) << "every status while the person stood said why the robot waited";
  EXPECT_GE(checks, 50);
  EXPECT_LT(max_v_waiting, 0.005) << "the robot waited";
  const bool blocked_at_end = last.status.obstacle.state == core::ObstacleState::blocked;
  const double waited_s = blocked_at_end ? last.status.obstacle.blocked_s : seconds(stopped);
  EXPECT_GE(waited_s, 59.0);
  if (blocked_at_end) {
    EXPECT_NE(text.find("BLOCKED: obstacle"), std::string::npos) << text;
  } else {
    EXPECT_NE(text.find("no latch"), std::string::npos) << text;
  }
  ASSERT_TRUE(last.status.nav_state == core::NavState::navigating || last.status.nav_state == core::NavState::lost);
  EXPECT_EQ(lost_unexplained, 0) << "a loss while blocked says so in the status";
  if (lost_checks > 0) {
    EXPECT_NE(lost_text.find("no latch"), std::string::npos) << lost_text;
  }

  // 3. The person steps up against the front bumper, filling the camera's view.
  const double bumper_x = last.truth.pose.x + body.front + 0.2 + 0.005;
  p = sim::boxSegments(person(bumper_x, 0.0));
  b.sim().setPeople({person(bumper_x, 0.0)});
  ASSERT_TRUE(runUntil(
      [](const Sample& s) {
        return s.status.robot.front_bumpers != 0 && s.status.obstacle.reason == core::BlockReason::bumper;
      },
      3.0, "the bumper"));
  EXPECT_NE(last.truth.front_bumpers, 0);
  EXPECT_EQ(last.truth.rear_bumpers, 0);
  // Filling the view: lost within lost_after_frames (a third of a second), and no latch for
  // longer than pipeline.lost_latch_s.
  bool lost_at_bumper = false;
  for (const core::Timestamp start = core::now(); seconds(start) < b.config.pipeline.lost_latch_s + 1.5;) {
    last.status = b.daemon->status();
    last.truth = b.sim().truth();
    lost_at_bumper = lost_at_bumper || last.status.nav_state == core::NavState::lost;
    ASSERT_FALSE(last.status.estop) << "standing at the bumper: latched "
                                    << pipeline::toString(last.status.estop_reason) << " (" << last.status.estop_detail
                                    << ")";
    if (last.status.nav_state == core::NavState::lost) {
      EXPECT_TRUE(last.status.lost_while_obstructed);
    }
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(lost_at_bumper) << "a person against the bumper hides the view";

  // 4. The person leaves.
  b.sim().setPeople({});
  const core::Timestamp left = core::now();
  double relocalized_s = -1.0;  // localization back (status navigating) after they left
  ASSERT_TRUE(runUntil(
      [&](const Sample& s) {
        if (relocalized_s < 0.0 && s.status.nav_state == core::NavState::navigating) relocalized_s = seconds(left);
        return s.truth.velocity.v > 0.02;
      },
      10.0, "resuming"));
  const double resume_s = seconds(left);
  EXPECT_FALSE(last.status.lost_while_obstructed);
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
      "%.2f s (silent_timeout_s %.1f) | ended '%s' %.2f m before the end | %.1f s in all | camera: localization "
      "lost in %d of %d status checks while the person stood, %s at the bumper, localized again %.2f s after they "
      "left; %s at the stop\n",
      stop_s, min_clearance, toString(at_stop.reason), at_stop.transducer, at_stop.nearest_range_m, waited_s, resume_s,
      oc.resume_delay_s, static_cast<unsigned long long>(malformed), silent_block_s, silent_stop_s, oc.silent_timeout_s,
      last.status.last_event.c_str(), remaining, seconds(t0), lost_checks, checks, lost_at_bumper ? "lost" : "not lost",
      relocalized_s, lost_at_stop ? "lost (the person hid the view)" : "localized");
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
  const std::vector<std::string> nav = run.trace.text("state");
  int blocked_rows = 0;  // blocked, or lost with the person in the way
  int bumper_rows = 0;
  int silent_rows = 0;
  int raised = 0;
  int blind = 0;  // moving while the navigator was not navigating
  for (std::size_t i = 0; i < state.size(); ++i) {
    if (verdict[i] != "sent") continue;
    if (state[i] == "blocked") {
      ++blocked_rows;
      if (sent_v[i] != 0.0) ++raised;
    } else if (nav[i] == "lost" && state[i] == "slowing") {
      ++blocked_rows;
    }
    bumper_rows += reason[i] == "bumper";
    silent_rows += reason[i] == "sonar_silent";
    if (sent_v[i] > std::max(v[i], 0.0) + 1e-9) ++raised;
    if (nav[i] != "navigating" && nav[i] != "end_of_map" && sent_v[i] > 0.0) ++blind;
  }
  EXPECT_GT(blocked_rows, 30 * 50) << "the minute's wait is in the trace";
  EXPECT_GT(bumper_rows, 0);
  EXPECT_GT(silent_rows, 0);
  EXPECT_EQ(raised, 0) << "sent above the navigator's command, or moving while blocked";
  EXPECT_EQ(blind, 0) << "commanded forward while not localized";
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

// The loss-while-obstructed rule's two parts (obstacle_stage.hpp): an echo in the way (slowing
// or blocked) or the bumper, freshly published, excuses a loss; silent sonar, a stale report,
// a clear governor or a disabled one do not. The loss then counts from the last moment.
TEST(ObstacleDaemon, ALossCountsOnlyFromWhenNothingWasInTheWayAnyMore) {
  const core::Timestamp now = core::now();
  const core::Duration fresh = std::chrono::milliseconds(167);
  pipeline::ObstaclePublished p;
  p.enabled = true;
  p.at = now - std::chrono::milliseconds(30);
  p.status.state = control::ObstacleState::blocked;
  for (const control::BlockReason r : {control::BlockReason::obstacle, control::BlockReason::bumper}) {
    p.status.reason = r;
    EXPECT_TRUE(pipeline::heldForObstacle(p, now, fresh)) << control::toString(r);
  }
  p.status.reason = control::BlockReason::sonar_silent;
  EXPECT_FALSE(pipeline::heldForObstacle(p, now, fresh)) << "silent sonar is a fault of its own";
  p.status.reason = control::BlockReason::obstacle;
  EXPECT_FALSE(pipeline::heldForObstacle(p, now + std::chrono::milliseconds(200), fresh)) << "stale";
  p.status.state = control::ObstacleState::slowing;
  p.status.reason = control::BlockReason::none;
  EXPECT_TRUE(pipeline::heldForObstacle(p, now, fresh)) << "an echo within slow_distance";
  p.status.state = control::ObstacleState::clear;
  EXPECT_FALSE(pipeline::heldForObstacle(p, now, fresh));
  p.status.reason = control::BlockReason::obstacle;
  p.status.state = control::ObstacleState::blocked;
  p.enabled = false;
  EXPECT_FALSE(pipeline::heldForObstacle(p, now, fresh));
  p.enabled = true;
  p.at = {};
  EXPECT_FALSE(pipeline::heldForObstacle(p, now, fresh)) << "never published";

  const core::Timestamp lost = now - std::chrono::seconds(30);
  EXPECT_EQ(pipeline::lossClockStart(lost, {}), lost) << "never held: from the loss's first frame";
  EXPECT_EQ(pipeline::lossClockStart(lost, now), now) << "held until now: nothing counted yet";
  EXPECT_EQ(pipeline::lossClockStart(now, lost), now) << "held before the loss began: the loss's own start";
}

}  // namespace
}  // namespace linenav::bench
