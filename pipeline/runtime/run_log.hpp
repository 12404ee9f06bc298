// SPDX-License-Identifier: MIT
// The directory every repeat leaves behind, so that a run can be looked at afterwards
// (`linenav run show`): STATE_DIR/runs/<UTC date-time>/ with
//   run.json      what ran (map directory, map id, camera, robot, start and end, why it
//                 ended, frame and verdict counts); "complete": false until the run ended,
//                 so a crashed daemon's run says so
//   config.yaml   the daemon's config as it was loaded (text of the file or string)
//   trace.csv     one row per frame the navigator saw: stage times, state, I_P/I_N/I_NN,
//                 match counts, switch decision, the law's terms, (v, omega), what the
//                 control stage did with the command, and the true pose on simulated sources;
//                 then what was handed to the robot (sent_v, sent_omega) and the obstacle
//                 governor's state, reason, nearest sonar, its range and free way
//   odometry.csv  the robot's odometry sampled at 10 Hz (time, x, y, theta, v, omega)
//   latch.json    every emergency-stop latch seen during the run (absent: none)
//
// Guarantees:
// - Nothing here runs on a pipeline thread. The stages only append to a FrameTrace (storage
//   reserved up front, frame_trace.hpp); RunLog's own writer thread, unpinned and at normal
//   priority, drains it into the files every 0.5 s and samples the odometry, so a daemon
//   that dies mid-run leaves the trace up to its last half second.
// - Bounded: at most `keep` run directories (this one included; the oldest are removed
//   when a run starts, only directories named like a run), and at most `trace_frames`
//   frames per log of a run (more are counted in run.json, not written).
// - A RunLog that cannot write (disk full, permissions) logs why once and stops writing;
//   it never stops or delays the repeat.
#pragma once

#include <nlohmann/json.hpp>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/config.hpp"
#include "linenav/core/types.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/pipeline/map/map.hpp"
#include "linenav/pipeline/runtime/frame_trace.hpp"

namespace linenav::pipeline {

class RunLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunLogOptions {
  std::filesystem::path runs_dir;    // STATE_DIR/runs
  int keep = 20;                     // run directories kept, the new one included (>= 1)
  std::size_t trace_frames = 54000;  // records per trace log (30 min at 30 fps)
  core::Duration flush_period = std::chrono::milliseconds(500);
  core::Duration odometry_period = std::chrono::milliseconds(100);
};

// What is known when a repeat starts.
struct RunStart {
  std::string map_dir;
  std::string map_id;  // mapId(map_dir)
  std::size_t key_images = 0;
  std::string map_source;   // the recording the map was built from
  std::string camera;       // camera.uri
  std::string robot;        // robot.port
  std::string config_name;  // where the config came from
  std::string config_text;  // its text; empty: the built-in defaults
};

struct OdometrySample {
  core::Timestamp time{};
  core::Pose2 pose;
  double v = 0.0;
  double omega = 0.0;
};
// Called from the writer thread; nullopt: no odometry now (link down).
using OdometrySource = std::function<std::optional<OdometrySample>()>;

class RunLog {
 public:
  // Creates the run directory (after removing the oldest runs beyond keep - 1) and writes
  // run.json and config.yaml; throws RunLogError naming the path when it cannot. With no
  // `trace` given one of options.trace_frames records per log is made.
  RunLog(RunLogOptions options, RunStart start, OdometrySource odometry = {}, std::shared_ptr<FrameTrace> trace = {});
  // finish("daemon stopped") when not finished.
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  // What the pipeline appends to (RepeatPipeline::setTrace).
  [[nodiscard]] std::shared_ptr<FrameTrace> trace() const noexcept { return trace_; }
  [[nodiscard]] const std::filesystem::path& dir() const noexcept { return dir_; }

  // An emergency-stop latch during the run; written to latch.json by the writer thread.
  // Any thread; takes a mutex no pipeline thread touches.
  void recordLatch(const std::string& reason, const std::string& detail);

  // After the pipeline stopped: drains what is left, writes run.json with "complete": true
  // and `end` (why the run ended), fsyncs the files. Idempotent.
  void finish(const std::string& end);

 private:
  void writerLoop(std::stop_token stop);
  void drain(bool all);
  void sampleOdometry();
  void writeLatches();
  void writeMeta(bool complete, const std::string& end);
  void fail(const std::string& what) noexcept;

  RunLogOptions options_;
  RunStart start_;
  OdometrySource odometry_;
  std::shared_ptr<FrameTrace> trace_;
  std::filesystem::path dir_;
  std::string started_iso_;
  core::Timestamp t0_{};

  // Writer thread only (and finish() after joining it).
  std::ofstream trace_csv_;
  std::ofstream odometry_csv_;
  std::size_t nav_done_ = 0;
  std::size_t acq_pos_ = 0;
  std::size_t sent_pos_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t late_ = 0;
  std::uint64_t latched_ = 0;
  std::uint64_t unsent_ = 0;
  std::uint64_t odometry_rows_ = 0;
  std::uint64_t switches_ = 0;
  bool failed_ = false;

  std::mutex latch_mutex_;
  std::vector<nlohmann::json> latches_;
  std::size_t latches_written_ = 0;
  bool finished_ = false;

  std::jthread writer_;
};

// The run log of a daemon's repeat as its config asks (state.dir, state.runs_kept,
// state.run_max_frames), the odometry from `robot`; with a `trace` given (tests) that one is
// filled. nullptr when the config keeps no runs, or when the directory cannot be made (the
// reason is logged: a run log never stands in the way of a repeat).
[[nodiscard]] std::unique_ptr<RunLog> startRunLog(const core::DaemonConfig& config, const std::string& map_dir,
                                                  const map::Map& map, const pioneer::Robot& robot,
                                                  std::shared_ptr<FrameTrace> trace = {});

// FNV-1a 64 of a map's map.yaml in hex: which map ran, even when the directory is later
// rebuilt under the same name. Throws RunLogError when map.yaml cannot be read.
[[nodiscard]] std::string mapId(const std::filesystem::path& map_dir);

// The run directory name for a UTC time: 2026-12-17T19-30-05Z (no ':' so it is a valid
// name everywhere); isRunName() accepts that form and a "-N" suffix for runs in one second.
[[nodiscard]] std::string runName(std::chrono::system_clock::time_point t);
[[nodiscard]] bool isRunName(const std::string& name);
// Removes the oldest run directories of runs_dir so that at most `keep` remain; only
// directories with a run's name are counted or touched. Returns the names removed.
std::vector<std::string> pruneRuns(const std::filesystem::path& runs_dir, int keep);
// The run directories of runs_dir, oldest first.
[[nodiscard]] std::vector<std::filesystem::path> listRuns(const std::filesystem::path& runs_dir);

// A run directory read back (linenav run show). Columns are looked up by the header name,
// so readers keep working when columns are added.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  bool truncated_last_row = false;  // a crash mid-write left a partial last line (dropped)

  [[nodiscard]] bool has(const std::string& column) const;
  // Numbers of a column; NaN where a cell is empty or not a number. Throws RunLogError for
  // a column that is not there.
  [[nodiscard]] std::vector<double> numbers(const std::string& column) const;
  [[nodiscard]] std::vector<std::string> text(const std::string& column) const;
};
// Throws RunLogError naming the file and line of a row with the wrong number of cells.
[[nodiscard]] CsvTable readCsv(const std::filesystem::path& file);

// clang-tidy's exception-escape follows nlohmann::json's noexcept move into its allocating
// value constructors (see ControlServer::Job).
struct RunData {  // NOLINT(bugprone-exception-escape)
  std::filesystem::path dir;
  nlohmann::json meta;     // run.json
  CsvTable trace;          // trace.csv
  CsvTable odometry;       // odometry.csv (empty when absent)
  nlohmann::json latches;  // latch.json (an empty array when absent)
};
// Throws RunLogError naming what is missing or malformed.
[[nodiscard]] RunData readRun(const std::filesystem::path& dir);

}  // namespace linenav::pipeline
