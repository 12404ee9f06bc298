// SPDX-License-Identifier: MIT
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
#include <optional>
#include <stdexcept>
#include <string>

#include "linenav/core/enum_names.hpp"
#include "linenav/core/nav_state.hpp"
#include "linenav/core/obstacle_state.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/pipeline/runtime/fault.hpp"
#include "linenav/pipeline/runtime/stage.hpp"

namespace linenav::pipeline {

// What the daemon is doing (daemon.hpp, "Modes").
enum class RunMode : std::uint8_t {
  idle,    // nothing runs; the robot is stopped
  paused,  // a map is loaded, nothing runs, the robot is stopped
  teach,
  repeat,
};
inline constexpr core::EnumNames<RunMode, 4> kRunModeNames{{"idle", "paused", "teach", "repeat"}};
static_assert(kRunModeNames.size() == static_cast<std::size_t>(RunMode::repeat) + 1);
[[nodiscard]] constexpr const char* toString(RunMode m) noexcept {
  return kRunModeNames.name(m);
}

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
  std::uint8_t front_bumpers = 0;  // bit per bumper segment, set = pressed
  std::uint8_t rear_bumpers = 0;
  std::uint64_t malformed_sonar = 0;  // sonar readings the driver dropped (malformed, no such index)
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

// The obstacle governor of the control stage (control/obstacle_governor.hpp), as the control
// thread last published it; present only while repeating.
struct ObstacleStatusView {
  bool present = false;
  core::ObstacleState state = core::ObstacleState::disabled;
  core::BlockReason reason = core::BlockReason::none;  // why blocked (none otherwise)
  int transducer = -1;             // sonar index of the nearest echo in the swept corridor, -1 none
  double nearest_range_m = -1.0;   // its range (-1 none)
  double nearest_gap_m = -1.0;     // free way ahead of the body to it along the arc (-1 none)
  double blocked_s = 0.0;          // time in the current stop
  double clear_s = 0.0;            // while blocked: time the way has been clear
  bool resuming = false;           // ramping up after a stop
  double speed_factor = 1.0;       // the fraction of the navigator's command let through
  std::uint64_t readings = 0;
  std::uint64_t garbage_readings = 0;  // non-finite or negative ranges
  std::uint64_t blocks = 0;            // stops so far
  std::uint64_t silent_blocks = 0;     // ... of which for silent front sonar
  std::uint64_t rotations_refused = 0;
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

// An enum with a names table (core/enum_names.hpp) travels in JSON as its name; a name the
// table does not have is refused naming it (a daemon newer than this client).
template <class E, const auto& Names>
struct EnumNameJson {
  static void to_json(nlohmann::json& j, E e) { j = Names.name(e); }
  static void from_json(const nlohmann::json& j, E& e) {
    const std::string name = j.get<std::string>();
    const std::optional<E> v = Names.parse(name);
    if (!v) throw std::runtime_error("status: '" + name + "' is not a value this client knows");
    e = *v;
  }
};

}  // namespace linenav::pipeline

template <>
struct nlohmann::adl_serializer<linenav::core::ObstacleState>
    : linenav::pipeline::EnumNameJson<linenav::core::ObstacleState, linenav::core::kObstacleStateNames> {};
template <>
struct nlohmann::adl_serializer<linenav::core::BlockReason>
    : linenav::pipeline::EnumNameJson<linenav::core::BlockReason, linenav::core::kBlockReasonNames> {};

namespace linenav::pipeline {

// Each part's JSON object has a key per field, named as the field (present: whether the
// object is there at all); missing keys keep the defaults. One list per struct, for both
// directions.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(LatencySummary, last_s, p50_s, p99_s, max_s, count)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(RobotStatus, connected, link_ok, motors_enabled, stalled, estop_pressed,
                                                battery_v, v, omega, x, y, theta, port, front_bumpers, rear_bumpers,
                                                malformed_sonar)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(SimTruthStatus, x, y, theta, v, omega, commanded_v, commanded_omega,
                                                motors_enabled, estops, commands, last_estop_s)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(ObstacleStatusView, state, reason, transducer, nearest_range_m,
                                                nearest_gap_m, blocked_s, clear_s, resuming, speed_factor, readings,
                                                garbage_readings, blocks, silent_blocks, rotations_refused)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(ServerStatus, clients, accepted, requests, evicted, idle_closed,
                                                slow_dropped, oversized, malformed, denied, busy, errors, fd_exhausted)

struct StatusSnapshot {
  RunMode mode = RunMode::idle;
  std::string map;                          // map directory in repeat and paused mode
  std::string recording;                    // recording directory in teach mode
  std::string last_event;                   // the last mode change not asked for, e.g. "repeat ended: end of map"
  std::optional<core::NavState> nav_state;  // in repeat mode
  int key_images = 0;
  int key_P = -1;
  int key_N = -1;
  int key_NN = -1;
  // The route followed (Navigator::routeName: "main", "main > arm1" across a join) and the map
  // key images (graph node ids) of I_P, I_N, I_NN; key_P.. index the route's own key images.
  std::string route;
  int node_P = -1;
  int node_N = -1;
  int node_NN = -1;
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
  // Localization is lost while the obstacle governor reports something in the robot's way
  // (which may hide the view; obstacle_stage.hpp): the robot waits without a latch until the
  // way clears, then initial localization must succeed within pipeline.lost_latch_s.
  bool lost_while_obstructed = false;
  bool estop = false;
  FaultReason estop_reason = FaultReason::none;
  std::string estop_detail;
  std::string estop_date;  // when the latch was recorded (ISO 8601 UTC)
  bool armed = false;      // the robot is commanded to move (state.dir/armed.json exists)
  bool healthy = true;
  RobotStatus robot;
  ObstacleStatusView obstacle;
  SimTruthStatus sim;
  ServerStatus server;
  double uptime_s = 0.0;
};

// Modes, navigation states and fault reasons are written by name ("nav_state" is "" outside
// repeat).
[[nodiscard]] nlohmann::json toJson(const StatusSnapshot& s);
// The inverse, for clients; missing keys keep their defaults. A mode or navigation state
// this build does not know throws std::runtime_error naming the key and the value (an
// unknown fault reason reads as FaultReason::unknown).
[[nodiscard]] StatusSnapshot fromJson(const nlohmann::json& j);
// chronyc-like lines: "Mode            : repeat".
[[nodiscard]] std::string toText(const StatusSnapshot& s);
// One line for systemd's STATUS=.
[[nodiscard]] std::string oneLine(const StatusSnapshot& s);

}  // namespace linenav::pipeline
