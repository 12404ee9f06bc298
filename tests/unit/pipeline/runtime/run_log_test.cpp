// SPDX-License-Identifier: MIT
// The run directory of a repeat (pipeline/runtime/run_log.hpp): what the writer makes of a
// FrameTrace filled the way the pipeline's stages fill it, the ring of runs, and reading
// runs back, complete, cut by a crash, or broken.
#include "linenav/pipeline/runtime/run_log.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "linenav/core/config.hpp"

namespace linenav::pipeline {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("linenav-runlog-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

RunStart someStart() {
  RunStart s;
  s.map_dir = "/maps/corridor";
  s.map_id = "0123456789abcdef";
  s.key_images = 45;
  s.map_source = "/recordings/corridor";
  s.camera = "sim:corridor";
  s.robot = "sim:";
  s.config_name = "bench.yaml";
  s.config_text = "camera: {uri: \"sim:corridor\"}\ncontrol: {lambda: 1.7}\n";
  return s;
}

// What the three stages append for one frame; verdict nullopt = the control stage skipped
// the command (a fresher one came).
void appendFrame(FrameTrace& t, core::Timestamp capture, int I_N, bool switched,
                 std::optional<SendRecord::Verdict> verdict, double x) {
  AcquireRecord a;
  a.capture = capture;
  a.delivered = capture + 2ms;
  a.has_truth = true;
  a.truth = {x, 0.5 * x, 0.1};
  t.acquired.append(a);
  NavRecord n;
  n.capture = capture;
  n.extract_start = capture + 3ms;
  n.extracted = capture + 10ms;
  n.matched = capture + 25ms;
  n.diag.state = NavState::navigating;
  n.diag.I_P = I_N - 1;
  n.diag.I_N = I_N;
  n.diag.I_NN = I_N + 1;
  n.diag.switched = switched;
  n.diag.counts.n_a_N = 40 + I_N;
  n.diag.counts.n_a_N_NN = 20 + I_N;
  n.diag.X_a = 0.01 * I_N;
  n.command = {0.15, 0.01 * I_N};
  t.navigated.append(n);
  if (verdict) {
    SendRecord s;
    s.capture = capture;
    s.done = capture + 30ms;
    s.verdict = *verdict;
    s.command = n.command;
    t.sent.append(s);
  }
}

TEST(RunLog, WritesEveryNavigatedFrameWithItsVerdictTruthAndOdometryWhileTheRunGoesOn) {
  const fs::path root = scratch("frames");
  RunLogOptions o;
  o.runs_dir = root / "runs";
  o.keep = 5;
  o.flush_period = 50ms;
  o.odometry_period = 10ms;
  std::atomic<double> odo_x{0.0};
  auto log = std::make_unique<RunLog>(o, someStart(), [&odo_x]() -> std::optional<OdometrySample> {
    return OdometrySample{core::now(), {odo_x.load(), 0.0, 0.0}, 0.15, 0.0};
  });
  const fs::path dir = log->dir();
  ASSERT_TRUE(isRunName(dir.filename().string())) << dir;
  // Written when the run starts: a crash from here on leaves a run marked incomplete.
  const nlohmann::json early = nlohmann::json::parse(slurp(dir / "run.json"));
  EXPECT_FALSE(early.at("complete").get<bool>());
  EXPECT_EQ(early.at("map").at("id"), "0123456789abcdef");

  FrameTrace& t = *log->trace();
  const core::Timestamp t0 = core::now();
  const std::vector<std::optional<SendRecord::Verdict>> verdicts = {
      SendRecord::Verdict::sent, SendRecord::Verdict::sent, std::nullopt,
      SendRecord::Verdict::late, SendRecord::Verdict::sent, SendRecord::Verdict::latched};
  int switches = 0;
  for (int i = 0; i < 60; ++i) {
    const bool sw = i % 10 == 9;
    switches += sw ? 1 : 0;
    appendFrame(t, t0 + i * 33ms, 1 + i / 10, sw, verdicts[static_cast<std::size_t>(i) % verdicts.size()], 0.01 * i);
    odo_x = 0.01 * i;
    if (i == 30) {
      std::this_thread::sleep_for(300ms);  // the writer drains what is there meanwhile
      const CsvTable partial = readCsv(dir / "trace.csv");
      EXPECT_GE(partial.rows.size(), 20u) << "the trace is written while the run goes on";
      log->recordLatch("stage_stall", "match stage silent for 0.6 s");
    }
  }
  std::this_thread::sleep_for(100ms);
  log->finish("repeat ended: end of map");

  const RunData r = readRun(dir);
  EXPECT_TRUE(r.meta.at("complete").get<bool>());
  EXPECT_EQ(r.meta.at("end"), "repeat ended: end of map");
  EXPECT_EQ(r.meta.at("map").at("key_images"), 45);
  EXPECT_EQ(r.meta.at("key_switches"), switches);
  ASSERT_EQ(r.trace.rows.size(), 60u);
  EXPECT_FALSE(r.trace.truncated_last_row);
  const std::vector<std::string> v = r.trace.text("verdict");
  int sent = 0;
  int late = 0;
  int latched = 0;
  int none = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto& want = verdicts[i % verdicts.size()];
    const std::string expect = !want                                ? "none"
                               : *want == SendRecord::Verdict::sent ? "sent"
                               : *want == SendRecord::Verdict::late ? "late"
                                                                    : "latched";
    EXPECT_EQ(v[i], expect) << "frame " << i;
    sent += expect == "sent";
    late += expect == "late";
    latched += expect == "latched";
    none += expect == "none";
  }
  EXPECT_EQ(r.meta.at("frames").at("sent"), sent);
  EXPECT_EQ(r.meta.at("frames").at("late"), late);
  EXPECT_EQ(r.meta.at("frames").at("latched"), latched);
  EXPECT_EQ(r.meta.at("frames").at("not_sent"), none);
  const std::vector<double> I_N = r.trace.numbers("I_N");
  const std::vector<double> n_a_N = r.trace.numbers("n_a_N");
  const std::vector<double> tx = r.trace.numbers("truth_x");
  const std::vector<double> ts = r.trace.numbers("t_s");
  const std::vector<double> sent_ms = r.trace.numbers("sent_ms");
  const std::vector<double> latency = r.trace.numbers("latency_ms");
  for (std::size_t i = 0; i < 60; ++i) {
    EXPECT_EQ(I_N[i], 1 + static_cast<int>(i) / 10);
    EXPECT_EQ(n_a_N[i], 41 + static_cast<int>(i) / 10);
    EXPECT_NEAR(tx[i], 0.01 * static_cast<double>(i), 1e-9);
    EXPECT_NEAR(latency[i], 25.0, 1e-3);
    EXPECT_EQ(std::isnan(sent_ms[i]), !verdicts[i % verdicts.size()].has_value());
    if (i > 0) {
      EXPECT_NEAR(ts[i] - ts[i - 1], 0.033, 2e-4);  // times to 0.1 ms
    }
  }
  // Odometry at 10 ms over >= 0.4 s of run.
  EXPECT_GE(r.odometry.rows.size(), 20u);
  ASSERT_EQ(r.latches.size(), 1u);
  EXPECT_EQ(r.latches[0].at("reason"), "stage_stall");
  EXPECT_EQ(r.meta.at("latches"), 1);
  // The config used, loadable as it was.
  const core::DaemonConfig c = core::parseConfig(slurp(dir / "config.yaml"), "config.yaml");
  EXPECT_DOUBLE_EQ(c.control.lambda, 1.7);
  fs::remove_all(root);
}

TEST(RunLog, TraceBeyondItsCapacityIsCountedNotWritten) {
  const fs::path root = scratch("overflow");
  RunLogOptions o;
  o.runs_dir = root / "runs";
  o.trace_frames = 10;
  RunLog log(o, someStart());
  const core::Timestamp t0 = core::now();
  for (int i = 0; i < 15; ++i) appendFrame(*log.trace(), t0 + i * 33ms, 1, false, SendRecord::Verdict::sent, 0.0);
  log.finish("stopped");
  const RunData r = readRun(log.dir());
  EXPECT_EQ(r.trace.rows.size(), 10u);
  EXPECT_EQ(r.meta.at("frames").at("trace_overflow").at("navigated"), 5);
  EXPECT_EQ(r.meta.at("frames").at("trace_capacity"), 10);
  fs::remove_all(root);
}

TEST(RunLog, KeepsTheNewestRunsAndTouchesNothingElseInTheDirectory) {
  const fs::path root = scratch("ring");
  const fs::path runs = root / "runs";
  const std::vector<std::string> old = {"2026-01-01T10-00-00Z", "2026-01-01T10-00-00Z-2", "2026-01-01T10-00-00Z-10",
                                        "2026-02-01T08-30-00Z", "2026-03-01T08-30-00Z"};
  for (const std::string& n : old) fs::create_directories(runs / n);
  fs::create_directories(runs / "notes");
  std::ofstream(runs / "README") << "mine\n";
  RunLogOptions o;
  o.runs_dir = runs;
  o.keep = 3;
  RunLog log(o, someStart());
  log.finish("stopped");
  const std::vector<fs::path> left = listRuns(runs);
  ASSERT_EQ(left.size(), 3u);
  EXPECT_EQ(left[0].filename(), "2026-02-01T08-30-00Z");
  EXPECT_EQ(left[1].filename(), "2026-03-01T08-30-00Z");
  EXPECT_EQ(left[2], log.dir());
  EXPECT_TRUE(fs::exists(runs / "notes"));
  EXPECT_TRUE(fs::exists(runs / "README"));
  fs::remove_all(root);
}

TEST(RunLog, RunNamesSortByTimeThenBySuffix) {
  EXPECT_TRUE(isRunName("2026-12-17T19-30-05Z"));
  EXPECT_TRUE(isRunName("2026-12-17T19-30-05Z-12"));
  EXPECT_FALSE(isRunName("2026-12-17T19:30:05Z"));
  EXPECT_FALSE(isRunName("notes"));
  EXPECT_EQ(runName(std::chrono::system_clock::from_time_t(0)), "1970-01-01T00-00-00Z");
}

TEST(RunLog, ARunCutByACrashReadsBackAsIncompleteWithItsLastPartialRowDropped) {
  const fs::path root = scratch("crash");
  RunLogOptions o;
  o.runs_dir = root / "runs";
  fs::path dir;
  {
    RunLog log(o, someStart());
    dir = log.dir();
    const core::Timestamp t0 = core::now();
    for (int i = 0; i < 5; ++i) appendFrame(*log.trace(), t0 + i * 33ms, 2, false, SendRecord::Verdict::sent, 0.0);
    log.finish("stopped");
  }
  // What a crash leaves: run.json from the start, a row cut in the middle.
  nlohmann::json meta = nlohmann::json::parse(slurp(dir / "run.json"));
  meta["complete"] = false;
  std::ofstream(dir / "run.json") << meta.dump();
  std::ofstream(dir / "trace.csv", std::ios::app) << "0.5,7,0,1.0";
  const RunData r = readRun(dir);
  EXPECT_FALSE(r.meta.at("complete").get<bool>());
  EXPECT_EQ(r.trace.rows.size(), 5u);
  EXPECT_TRUE(r.trace.truncated_last_row);
  fs::remove_all(root);
}

TEST(RunLog, ABrokenRunIsRefusedNamingTheFileAndLine) {
  const fs::path root = scratch("broken");
  RunLogOptions o;
  o.runs_dir = root / "runs";
  RunLog log(o, someStart());
  const core::Timestamp t0 = core::now();
  for (int i = 0; i < 3; ++i) appendFrame(*log.trace(), t0 + i * 33ms, 2, false, SendRecord::Verdict::sent, 0.0);
  log.finish("stopped");
  const fs::path dir = log.dir();
  { std::ofstream(dir / "trace.csv", std::ios::app) << "1,2,3\n"; }
  try {
    (void)readRun(dir);
    FAIL() << "a row with 3 cells was accepted";
  } catch (const RunLogError& e) {
    EXPECT_NE(std::string(e.what()).find("trace.csv:5: 3 cells"), std::string::npos) << e.what();
  }
  fs::remove(dir / "run.json");
  try {
    (void)readRun(dir);
    FAIL() << "a directory without run.json was accepted";
  } catch (const RunLogError& e) {
    EXPECT_NE(std::string(e.what()).find("run.json: missing"), std::string::npos) << e.what();
  }
  fs::remove_all(root);
}

TEST(RunLog, MapIdChangesWithOneByteOfMapYaml) {
  const fs::path root = scratch("mapid");
  std::ofstream(root / "map.yaml") << "format: 3\nkey_images: 12\n";
  const std::string a = mapId(root);
  std::ofstream(root / "map.yaml") << "format: 3\nkey_images: 13\n";
  const std::string b = mapId(root);
  EXPECT_EQ(a.size(), 16u);
  EXPECT_NE(a, b);
  EXPECT_THROW((void)mapId(root / "nowhere"), RunLogError);
  fs::remove_all(root);
}

TEST(RunLog, TheDaemonKeepsNoRunWhenTheConfigSaysSoOrTheDirectoryCannotBeMade) {
  const fs::path root = scratch("daemon");
  std::ofstream(root / "map.yaml") << "format: 3\n";
  std::ofstream(root / "a-file") << "x";
  map::Map m;
  // The robot is only read from the writer thread; none is needed for runs that never start.
  struct NoRobot final : pioneer::Robot {
    void connect() override {}
    void disconnect() noexcept override {}
    void command(core::VelocityCommand) noexcept override {}
    void commandWheels(double, double) noexcept override {}
    void stop() noexcept override {}
    void emergencyStop() noexcept override {}
    void enableMotors(bool) noexcept override {}
    [[nodiscard]] pioneer::RobotState state() const noexcept override { return {}; }
    [[nodiscard]] pioneer::RobotIdentity identity() const override { return {}; }
  } robot;
  core::DaemonConfig c;
  c.state.dir = (root / "state").string();
  c.state.runs_kept = 0;
  EXPECT_EQ(startRunLog(c, root.string(), m, robot), nullptr);
  c.state.runs_kept = 2;
  c.state.dir = (root / "a-file").string();  // a file where the state directory should be
  EXPECT_EQ(startRunLog(c, root.string(), m, robot), nullptr);
  c.state.dir = (root / "state").string();
  std::unique_ptr<RunLog> log = startRunLog(c, root.string(), m, robot);
  ASSERT_NE(log, nullptr);
  log->finish("stopped");
  const RunData r = readRun(log->dir());
  EXPECT_EQ(r.meta.at("map").at("id"), mapId(root));
  EXPECT_EQ(r.odometry.rows.size(), 0u) << "a robot never heard from gives no odometry";
  fs::remove_all(root);
}

}  // namespace
}  // namespace linenav::pipeline
