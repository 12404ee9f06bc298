// The daemon's status as one value: what `linenavctl status` prints as "Key : value" lines
// (in the manner of chronyc tracking) and `--json` prints as one JSON object. The status
// server assembles it on request from atomics, histograms and seqlocked snapshots, so a
// client never blocks a pipeline thread.
//
// Only nlohmann_json and header-only types: the control client library (linenavctl) has it
// without the pipeline.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <string>

#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/pipeline/runtime/fault.hpp"
#include "linenav/pipeline/runtime/stage.hpp"

namespace linenav::pipeline {

struct LatencySummary {
  double last_s = 0.0;
  double p50_s = 0.0;
  double p99_s = 0.0;
  double max_s = 0.0;
  std::uint64_t count = 0;
};

struct RobotStatus {
  bool connected = false;
  bool link_ok = false;
  bool motors_enabled = false;
  bool stalled = false;
  bool estop_pressed = false;
  double battery_v = 0.0;
  double v = 0.0;      // measured (SIP wheel speeds), m/s: what the robot does, not what was asked
  double omega = 0.0;  // measured, rad/s
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
  std::string port;
};

// The robot part of a snapshot, from the driver's last state.
[[nodiscard]] RobotStatus robotStatus(const pioneer::RobotState& r) noexcept;

// The simulated robot's ground truth, when the robot is the simulated Pioneer (robot.port
// = sim:): what the wheels really do, measured on the simulator's side of the serial line.
struct SimTruthStatus {
  bool present = false;
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
  double v = 0.0;            // actual, m/s
  double omega = 0.0;        // actual, rad/s
  double commanded_v = 0.0;  // the setpoint the simulator last received
  double commanded_omega = 0.0;
  bool motors_enabled = false;
  std::uint64_t estops = 0;  // E_STOP packets received
  std::uint64_t commands = 0;
  // When the latest E_STOP arrived, on the steady clock (CLOCK_MONOTONIC, the same in
  // every process of the machine), in seconds; 0: none yet.
  double last_estop_s = 0.0;
};

// The control socket's counters: what hostile or broken clients cost the server.
struct ServerStatus {
  bool present = false;
  int clients = 0;  // connected now
  std::uint64_t accepted = 0;
  std::uint64_t requests = 0;
  std::uint64_t evicted = 0;       // closed to make room (client cap), the oldest idle first
  std::uint64_t idle_closed = 0;   // closed after the idle timeout
  std::uint64_t slow_dropped = 0;  // output buffer full: a client that does not read
  std::uint64_t oversized = 0;     // a line longer than the limit
  std::uint64_t malformed = 0;     // not JSON, not UTF-8, not an object with "cmd"
  std::uint64_t denied = 0;        // operator commands from viewers
  std::uint64_t busy = 0;          // operator commands refused: the queue was full
  std::uint64_t errors = 0;        // exceptions caught in the server loop
  std::uint64_t fd_exhausted = 0;  // accept() found no file descriptor (EMFILE/ENFILE)
};

struct StatusSnapshot {
  std::string mode = "idle";  // idle | teach | repeat | paused (map loaded, robot stopped)
  std::string map;            // map directory in repeat and paused mode
  std::string recording;      // recording directory in teach mode
  std::string last_event;     // the last mode change not asked for, e.g. "repeat ended: end of map"
  std::string nav_state;      // e.g. localizing, tracking, end_of_map, lost
  int key_images = 0;
  int key_P = -1;
  int key_N = -1;
  int key_NN = -1;
  int matches_a_N = 0;     // n(I_a, I_N)
  int matches_a_N_NN = 0;  // n(I_a, I_N, I_NN)
  double v = 0.0;      // the navigator's command (before the safety gate; not sent while latched)
  double omega = 0.0;
  std::array<LatencySummary, kStageCount> stages{};
  LatencySummary end_to_end;
  std::uint64_t frames = 0;
  std::uint64_t commands_sent = 0;
  std::uint64_t deadline_misses = 0;
  int consecutive_misses = 0;
  std::uint64_t drops = 0;                // items refused by full rings
  std::uint64_t skipped = 0;              // stale items skipped by vision stages
  std::uint64_t localization_losses = 0;  // losses so far (regained within the latch time or not)
  bool bridging = false;  // rotating in place through a loss in a turn, re-localizing (navigation.bridge_*)
  int bridges = 0;        // such bridges since the repeat started
  bool hold = false;
  bool estop = false;
  FaultReason estop_reason = FaultReason::none;
  std::string estop_detail;
  std::string estop_date;  // when the latch was recorded (ISO 8601 UTC)
  bool armed = false;      // the robot is commanded to move (state.dir/armed.json exists)
  bool healthy = true;
  RobotStatus robot;
  SimTruthStatus sim;
  ServerStatus server;
  double uptime_s = 0.0;
};

[[nodiscard]] nlohmann::json toJson(const StatusSnapshot& s);
// The inverse, for clients; missing keys keep their defaults.
[[nodiscard]] StatusSnapshot fromJson(const nlohmann::json& j);
// chronyc-like lines: "Mode            : repeat".
[[nodiscard]] std::string toText(const StatusSnapshot& s);
// One line for systemd's STATUS=.
[[nodiscard]] std::string oneLine(const StatusSnapshot& s);

}  // namespace linenav::pipeline
