// SPDX-License-Identifier: MIT
// The threaded daemon closes the loop in the simulated world (issue #7, "Done when"): a map
// taught offline, linenavd's Daemon repeating it from an offset start with the simulated
// Pioneer over its pty (real ARCOS driver) and the simulated camera at 30 fps, in real
// time. The robot's true pose is sampled at 50 Hz and compared with the taught trajectory,
// as the offline loop of tests/integration/closed_loop_test.cpp does. The world is
// LINENAV_WORLD; the bounds are LINENAV_MAX_DEVIATION_M (max lateral deviation after 3 m)
// and LINENAV_CONVERGE_M (distance to first come within 5 cm).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <vector>

#include "../../hil/daemon/bench.hpp"
#include "linenav/pipeline/runtime/run_log.hpp"

namespace linenav::bench {
namespace {

using namespace std::chrono_literals;

const std::string kWorld = LINENAV_WORLD;
constexpr double kDeg = std::numbers::pi / 180.0;

// The robot's true state sampled by the test thread.
struct TruthSample {
  core::Timestamp time{};
  sim::SimTruth truth;
};

// With LINENAV_TRACE=PREFIX set, writes PREFIX_repeat.csv: one row per frame the navigator
// saw, in the columns of `linenav demo --trace` (t from the first frame, the pose the frame
// was rendered from) followed by the pipeline's own: frames skipped before it, capture to
// matched and capture to sent (ms, -1 = not sent), and the robot's measured (v, omega) at
// capture.
void writeTrace(const std::string& prefix, const pipeline::FrameTrace& trace, const sim::Path& reference,
                const std::vector<TruthSample>& truth) {
  const std::string path = prefix + "_repeat.csv";
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write the trace");
  out << "t,x,y,theta,lateral,along,state,I_P,I_N,I_NN,lines,n_P_a,n_a_N,n_a_NN,n_a_N_NN,n_P_a_N,decision,"
         "ibvs,control_lines,three_view,X_a,X_N,X_NN,J_a,omega_law,v,omega,skipped,matched_ms,sent_ms,robot_v,"
         "robot_omega\n";
  const std::size_t n_acq = trace.acquired.size();
  const std::size_t n_sent = trace.sent.size();
  std::size_t a = 0;
  std::size_t s = 0;
  std::size_t k = 0;
  const std::size_t n_nav = trace.navigated.size();
  if (n_nav == 0) return;
  const core::Timestamp t0 = trace.navigated[0].capture;
  for (std::size_t i = 0; i < n_nav; ++i) {
    const pipeline::NavRecord& r = trace.navigated[i];
    while (a < n_acq && trace.acquired[a].capture < r.capture) ++a;
    const core::Pose2 p = a < n_acq && trace.acquired[a].capture == r.capture ? trace.acquired[a].truth : core::Pose2{};
    while (s < n_sent && trace.sent[s].capture < r.capture) ++s;
    double sent_ms = -1.0;
    if (s < n_sent && trace.sent[s].capture == r.capture &&
        trace.sent[s].verdict == pipeline::SendRecord::Verdict::sent) {
      sent_ms = core::toSeconds(trace.sent[s].done - r.capture) * 1e3;
    }
    while (k + 1 < truth.size() && truth[k + 1].time <= r.capture) ++k;
    const core::VelocityCommand measured = truth.empty() ? core::VelocityCommand{} : truth[k].truth.velocity;
    const sim::Path::Projection pr = reference.project({p.x, p.y});
    const NavDiagnostics& d = r.diag;
    out << core::toSeconds(r.capture - t0) << ',' << p.x << ',' << p.y << ',' << p.theta << ',' << pr.lateral << ','
        << pr.along << ',' << toString(d.state) << ',' << d.I_P << ',' << d.I_N << ',' << d.I_NN << ',' << d.lines
        << ',' << d.counts.n_P_a << ',' << d.counts.n_a_N << ',' << d.counts.n_a_NN << ',' << d.counts.n_a_N_NN << ','
        << d.counts.n_P_a_N << ',' << map::toString(d.decision) << ',' << control::toString(d.ibvs) << ','
        << d.control_lines << ',' << d.three_view << ',' << d.X_a << ',' << d.X_N << ',' << d.X_NN << ',' << d.J_a
        << ',' << d.omega_law << ',' << r.command.v << ',' << r.command.omega << ',' << r.skipped_before << ','
        << core::toSeconds(r.matched - r.capture) * 1e3 << ',' << sent_ms << ',' << measured.v << ',' << measured.omega
        << '\n';
  }
  std::printf("[daemon-loop %s] trace: %s (%zu frames)\n", kWorld.c_str(), path.c_str(), n_nav);
}

// The run directory the repeat left in state.dir/runs (pipeline/runtime/run_log.hpp) holds
// every frame the navigator saw and the robot's odometry, and `linenav run show` draws it
// with the path of the ground truth, as long as the robot drove. LINENAV_RUN_PLOT=FILE
// keeps the plot (the bench's directory is removed with it).
void checkRunDirectory(Bench& b, double driven_m) {
  b.daemon->idle();  // finishes the run when the repeat did not reach the end
  const std::vector<fs::path> runs = pipeline::listRuns(b.dir / "state" / "runs");
  ASSERT_EQ(runs.size(), 1u) << "one repeat, one run directory";
  const pipeline::RunData run = pipeline::readRun(runs[0]);
  EXPECT_TRUE(run.meta.at("complete").get<bool>());
  const std::size_t navigated = run.meta.at("frames").at("navigated").get<std::size_t>();
  EXPECT_EQ(run.trace.rows.size(), navigated);
  EXPECT_GT(navigated, 100u);
  EXPECT_EQ(run.meta.at("frames").at("trace_overflow").at("navigated"), 0);
  const double duration_s = run.meta.at("duration_s").get<double>();
  EXPECT_GE(static_cast<double>(run.odometry.rows.size()), 0.8 * 10.0 * duration_s) << "odometry at 10 Hz";
  const char* keep = std::getenv("LINENAV_RUN_PLOT");
  const std::string png = keep != nullptr ? std::string(keep) : (b.dir / "run.png").string();
  const std::string cmd = std::string(LINENAV_TOOL) + " run show " + runs[0].string() + " --out " + png + " --json";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
  ASSERT_EQ(::pclose(pipe), 0) << cmd << "\n" << out;
  const nlohmann::json shown = nlohmann::json::parse(out);
  std::printf("[daemon-loop %s] run %s: %s\n", kWorld.c_str(), runs[0].c_str(), out.c_str());
  EXPECT_EQ(shown.at("frames").get<std::size_t>(), navigated);
  EXPECT_EQ(shown.at("key_switches"), run.meta.at("key_switches"));
  EXPECT_GT(shown.at("key_switches").get<int>(), 5) << "the repeat drove through the map";
  ASSERT_TRUE(shown.at("path").is_object());
  EXPECT_EQ(shown.at("path").at("source"), "ground_truth");
  EXPECT_NEAR(shown.at("path").at("length_m").get<double>(), driven_m, 0.1 * driven_m);
  EXPECT_GT(fs::file_size(png), 20000u);
}

TEST(DaemonLoop, RepeatsTheTaughtPathFromAnOffsetStartAndStopsAtTheEndOfTheMap) {
  const TaughtMap& m = taughtMap(kWorld);
  const sim::Scene scene = sim::buildScene(sim::loadWorld(sim::findWorld(kWorld)));
  BenchOptions o;
  o.world = kWorld;
  o.lost_after_frames = 10;  // the config default, as offline
  o.tight_timing = false;    // the config's robot link and stall timings
  o.start = sim_loop::offsetStart(m.reference, 2.0, 0.25, 8.0 * kDeg);  // the offline test's start
  Bench b("loop-" + kWorld, o);
  const char* trace_prefix = std::getenv("LINENAV_TRACE");
  std::shared_ptr<pipeline::FrameTrace> trace;
  std::vector<TruthSample> truth_log;
  if (trace_prefix != nullptr) {
    trace = std::make_shared<pipeline::FrameTrace>(std::size_t{1} << 16);
    truth_log.reserve(std::size_t{1} << 16);
  }
  b.daemon->startRepeat(m.dir, trace);

  const double time_limit_s = m.length_m / b.config.control.v_turn + 60.0;
  double progress_t = 0.0;  // as offline: a run that gets nowhere for 20 s has failed
  double progress_d = 0.0;
  const core::Timestamp t0 = core::now();
  double driven = 0.0;
  double sum_abs = 0.0;
  double sum_sq = 0.0;
  double max_abs = 0.0;
  int counted = 0;
  std::optional<double> converge_m;
  std::optional<sim::Collision> collision;
  // Status v == 0 while the robot drives (the room-run oddity): printed, not asserted.
  // Status v is the navigator's command, not the robot's speed: a zero while the state stays
  // "navigating" is one of its stops on a frame without a usable control law (immediate for
  // a degenerate J_a), while the accel-limited robot is still rolling.
  int zero_v_while_moving = 0;
  int moving_samples = 0;
  core::Pose2 last = b.sim().truth().pose;
  bool ended = false;
  int samples = 0;
  pipeline::StatusSnapshot run;  // the last status while repeating (idle has no pipeline figures)
  while (core::toSeconds(core::now() - t0) < time_limit_s) {
    std::this_thread::sleep_for(20ms);
    const sim::SimTruth t = b.sim().truth();
    if (trace) truth_log.push_back({core::now(), t});
    driven += std::hypot(t.pose.x - last.x, t.pose.y - last.y);
    last = t.pose;
    const double lateral = m.reference.project({t.pose.x, t.pose.y}).lateral;
    if (!converge_m && std::abs(lateral) < 0.05) converge_m = driven;
    if (driven >= 3.0) {
      sum_abs += std::abs(lateral);
      sum_sq += lateral * lateral;
      max_abs = std::max(max_abs, std::abs(lateral));
      ++counted;
    }
    if (!collision) collision = sim::checkCollision(scene, t.pose);
    const double elapsed = core::toSeconds(core::now() - t0);
    if (elapsed - progress_t > 20.0) {
      if (driven - progress_d < 0.1) break;
      progress_t = elapsed;
      progress_d = driven;
    }
    if (++samples % 10 == 0) {
      const pipeline::StatusSnapshot s = b.daemon->status();
      if (s.mode == pipeline::RunMode::repeat) run = s;
      if (s.mode == pipeline::RunMode::repeat && s.nav_state == core::NavState::navigating && t.velocity.v > 0.05) {
        ++moving_samples;
        if (std::abs(s.v) < 1e-3) ++zero_v_while_moving;
      }
      if (s.mode == pipeline::RunMode::idle) {
        ended = s.last_event == "repeat ended: end of map";
        break;
      }
      if (s.estop) break;
    }
  }
  const pipeline::StatusSnapshot s = b.daemon->status();
  const double remaining = m.reference.length() - m.reference.project({last.x, last.y}).along;
  const double mean = counted > 0 ? sum_abs / counted : 0.0;
  const double rms = counted > 0 ? std::sqrt(sum_sq / counted) : 0.0;
  std::printf(
      "[daemon-loop %s] %.1f s: ended %s (%s), estop %s | converge %s m | after 3 m: mean %.3f rms %.3f max %.3f m | "
      "stopped %.2f m before the end | driven %.1f m | frames %llu, commands %llu, misses %llu, e2e p99 %.1f ms, "
      "localization lost %llu times | "
      "status v = 0 in %d of %d moving samples\n",
      kWorld.c_str(), core::toSeconds(core::now() - t0), ended ? "at end of map" : "no", s.last_event.c_str(),
      s.estop ? pipeline::toString(s.estop_reason) : "no", converge_m ? std::to_string(*converge_m).c_str() : "never",
      mean, rms, max_abs, remaining, driven, static_cast<unsigned long long>(run.frames),
      static_cast<unsigned long long>(run.commands_sent), static_cast<unsigned long long>(run.deadline_misses),
      run.end_to_end.p99_s * 1000.0, static_cast<unsigned long long>(run.localization_losses), zero_v_while_moving,
      moving_samples);
  if (trace) writeTrace(trace_prefix, *trace, m.reference, truth_log);
  checkRunDirectory(b, driven);
  ::testing::Test::RecordProperty("max_m", std::to_string(max_abs));
  EXPECT_TRUE(ended) << "the daemon did not stop at the end of the map";
  EXPECT_FALSE(s.estop) << pipeline::toString(s.estop_reason) << ": " << s.estop_detail;
  EXPECT_FALSE(collision.has_value()) << "touched " << (collision ? collision->what : "");
  EXPECT_LT(remaining, 1.5) << "stopped too early";
  ASSERT_TRUE(converge_m.has_value()) << "never within 5 cm of the taught path";
  EXPECT_LE(*converge_m, LINENAV_CONVERGE_M);
  EXPECT_LE(max_abs, LINENAV_MAX_DEVIATION_M);
}

}  // namespace
}  // namespace linenav::bench
