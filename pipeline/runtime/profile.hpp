// SPDX-License-Identifier: MIT
// The deadline profile of the threaded repeat pipeline as one value, and its three faces:
// text (for a person), JSON (for machines; `linenav profile --json`) and a PNG histogram.
//
// Every latency is summarised from a core::LatencyHistogram (log buckets, 24 per decade):
// a percentile is the upper edge of the bucket holding it (at most ~10% above the true
// value), clamped to the exact maximum. The report is filled by profile_run.cpp; the
// formatting here depends on nothing but the numbers, so it is tested on known histograms.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "linenav/core/latency_histogram.hpp"

namespace linenav::pipeline {

struct Percentiles {
  double p50_s = 0.0;
  double p90_s = 0.0;
  double p99_s = 0.0;
  double p999_s = 0.0;
  double max_s = 0.0;
  std::uint64_t count = 0;
};

// One latency distribution: its name, percentiles and bucket counts (for the PNG).
struct LatencyProfile {
  std::string name;
  std::string what;  // from where to where it is measured, one line
  Percentiles p;
  std::vector<std::uint64_t> buckets;  // core::LatencyHistogram::kBuckets entries
};

[[nodiscard]] Percentiles percentilesOf(const core::LatencyHistogram& h);
[[nodiscard]] LatencyProfile latencyProfile(std::string name, std::string what, const core::LatencyHistogram& h);

struct ProfileReport {
  std::string source;         // e.g. "sim:corridor", "replay:/data/rec"
  double requested_s = 0.0;   // --seconds
  double measured_s = 0.0;    // wall time the pipeline ran
  double navigating_s = 0.0;  // of which the navigator was in state "navigating"
  std::string end_state;      // navigator state at the end
  double fps = 0.0;           // camera rate asked for
  double deadline_s = 0.0;
  double command_period_s = 0.0;  // the robot driver's resend period (robot.command_period_s)
  double link_timeout_s = 0.0;    // and its link timeout (robot.link_timeout_s)

  std::uint64_t frames = 0;
  std::uint64_t commands_sent = 0;
  std::uint64_t deadline_misses = 0;
  int longest_miss_run = 0;
  std::uint64_t drops = 0;
  std::uint64_t skipped = 0;

  // Per stage (acquire, extract, match, control, and "wire" when it was measured).
  std::vector<LatencyProfile> stages;
  // Capture time to the command written on the wire when wire_measured, else to the
  // command handed to the driver (the pipeline's own end point).
  LatencyProfile end_to_end;
  // Capture time to Robot::command() returned, as RepeatPipeline records it.
  LatencyProfile end_to_end_pipeline;
  bool wire_measured = false;
  std::uint64_t wire_unpaired = 0;         // commands superseded before the driver wrote them
  std::uint64_t wire_deadline_misses = 0;  // written on the wire after capture + deadline
  LatencyProfile period;                   // time between consecutive frames at acquisition
  // Exact statistics of the intervals between consecutive capture stamps (every frame the
  // camera delivered), finer than the histogram's ~10% buckets.
  struct Interval {
    double mean_s = 0.0;
    double stddev_s = 0.0;
    double min_s = 0.0;
    double max_s = 0.0;
    double max_jitter_s = 0.0;  // max |interval - 1/fps|
    std::uint64_t count = 0;
  } capture_interval;

  bool realtime_granted = false;
  std::string realtime_note;  // why not, when refused
  bool memory_locked = false;
  int stress_threads = 0;
  double render_mean_s = 0.0;  // the simulated camera's rendering, measured alone; 0 if none
  double render_max_s = 0.0;
  double render_cpu_mean_s = 0.0;  // the same in CPU time of the rendering thread
  int latches = 0;                 // emergency stops latched (and released) during the run
  std::string latch_reasons;       // comma-separated
  std::string load_average;        // /proc/loadavg at the end
  // The live view, when attached (ProfileSpec::view): what its one viewer received.
  bool view = false;
  std::uint64_t view_frames_received = 0;
  double view_fps = 0.0;                    // received, over the repeat
  std::uint64_t view_frames_published = 0;  // by the match stage
  std::uint64_t view_frames_dropped = 0;    // by the server for the viewer
  double view_draw_ms_max = 0.0;            // drawing and encoding one frame
  double view_draw_ms_last = 0.0;
};

[[nodiscard]] nlohmann::json toJson(const ProfileReport& r);
[[nodiscard]] std::string toText(const ProfileReport& r);
// Log-scale latency axis, one panel per stage plus end-to-end, the deadline as a red line.
// Throws std::runtime_error naming the file when it cannot be written.
void writeHistogramPng(const ProfileReport& r, const std::string& path);

}  // namespace linenav::pipeline
