// SPDX-License-Identifier: MIT
// The daemon's configuration (conf/linenavd.yaml) as typed structs with defaults.
// loadConfig() validates everything up front: an unknown key, a wrong type or an
// out-of-range value is a ConfigError naming the file, the key and what was expected, so
// the daemon never starts half-configured. conf/linenavd.yaml documents every key.
#pragma once

#include <optional>
#include <string>

#include "linenav/core/yaml_reader.hpp"

namespace linenav::core {

struct StageThreadConfig {
  std::optional<int> cpu;       // pin to this CPU
  std::optional<int> priority;  // SCHED_FIFO priority 1..99; absent = normal scheduling
};

struct CameraConfig {
  std::string uri = "sim:corridor";  // aravis:ID-OR-IP, v4l2:/dev/videoN, replay:DIR, sim:WORLD
  int width = 640;
  int height = 480;
  double fps = 30.0;
  std::string calibration;  // OpenCV calibration file; empty = the map's intrinsics
  bool undistort = true;
  double lost_after_s = 1.0;  // no frame for this long = camera lost
};

struct RobotConfig {
  std::string port = "sim:";  // /dev/ttyS0, /dev/ttyUSB0, tcp:HOST:PORT, sim:
  int baud = 9600;
  double command_period_s = 0.1;  // resend the latest command at least this often
  double link_timeout_s = 0.5;    // no SIP for this long = link lost
  std::string reconnect = "never";  // never | always
  // The driver's I/O thread (the one that writes to the robot): pinned and SCHED_FIFO above
  // every pipeline stage, so the port is served whatever the stages do. Without a priority
  // it takes one above the highest pipeline.threads priority (normal scheduling when no
  // stage has one).
  StageThreadConfig io_thread;
};

struct GamepadConfig {
  std::string device;  // usb:VID:PID, usb:auto, or empty for none
  double max_v = 0.3;      // m/s at full stick
  double max_omega = 0.8;  // rad/s at full stick
};

struct NavigationConfig {
  std::string map;  // map directory loaded at start in repeat mode; empty = idle
  int min_three_view_matches = 30;   // Sec. II-C key image criterion (20 there; map::SelectorParams)
  double min_inlier_ratio = 0.5;     // Sec. II-C key image criterion
  // Key image selection beyond Sec. II-C (map::SelectorParams says why): the fraction of
  // I_k's first shared lines below which few triplets make a key image (0 = the absolute
  // criterion alone), the motion below which RANSAC is skipped (px; 0 = always run), and the
  // full rematch of I_k with every frame (false = {M_kcc} becomes {M_kcp}).
  double min_three_view_fraction = 0.6;
  double min_motion_px = 4.0;
  bool rematch_key_lines = true;
  double trifocal_threshold_px = 2.0;  // RANSAC inlier threshold, pixels of the map's camera
  int lost_after_frames = 10;        // too few matches this many frames = localization lost
  int min_matches = 8;               // fewer than this in a frame counts towards "lost"
  // A loss of localization while turning first rotates in place on the turn's omega for at
  // most bridge_rad and bridge_s, re-localizing over the bridge_keys key images from I_P on
  // (pipeline/map/navigator.hpp); bridge_rad = 0: stop at once, the paper's behaviour.
  double bridge_rad = 0.8;
  double bridge_s = 12.0;
  int bridge_keys = 12;
  // Initial localization (map::LocalizerParams, NavigatorOptions): the side of I_k from the
  // segments' shared lines (false = the neighbour with the second-most matches), and the frames
  // in a row that must agree before the robot moves (1 = trust one frame).
  bool segment_check = true;
  int initial_agreement = 2;
  // A degenerate J_a is driven through on the last usable omega for degenerate_hold_s,
  // decaying with degenerate_decay_s (NavigatorOptions; 0 = slow down at once / held as is).
  double degenerate_hold_s = 2.0;
  double degenerate_decay_s = 0.5;
  // The end of the route (pipeline/map/navigator.hpp): drive on to the last key image's view
  // and stop there, slowing down over the last end_slow_m of taught distance to end_speed.
  // end_approach = false, end_slow_m = 0: stop once I_N is the last key image (the paper).
  bool end_approach = true;
  double end_slow_m = 1.0;  // m, 0..10
  double end_speed = 0.05;  // m/s, > 0
  // Repeated textures (pipeline/matching/match.hpp dropAmbiguous, map/switching.hpp): a line
  // with a look-alike as plausible in position does not vote (0 = every match, the paper),
  // and a switch stays provisional this many images (0 = trusted at once, the paper).
  double ambiguity_ratio = 0.0;  // 0..1; 0 = every match votes (the paper)
  int switch_trial_frames = 6;   // >= 0
};

// Line features (pipeline/features): what the map is built with and the repeat matches.
struct FeaturesConfig {
  double describe_smoothing_px = 3.0;  // Gaussian sigma before the line band descriptor; 0 = none
};

// Line matching (pipeline/matching).
struct MatchingConfig {
  bool three_view_nearest = true;  // c must be b's nearest line too; false = the paper's chaining
};

struct ControlConfig {
  double lambda = 1.5;     // IBVS gain, eq. (13)/(14); see conf/linenavd.yaml
  double h1 = 1.0;         // weight of X_a - X_N, eq. (14); see conf/linenavd.yaml
  double h2 = 0.0;         // weight of X_a - X_NN; h1 + h2 = 1
  double epsilon = 1e-3;   // keeps J_a +- epsilon away from zero
  double lateral_gain = 4.0;  // 1/s, lateral term beyond eq. (14) (control/ibvs_law.hpp); 0 = paper
  double outlier_k = 3.0;     // lines inconsistent with the majority left out (control/ibvs_law.hpp); 0 = paper
  int min_three_view_lines = 8;  // fewer lines in I_a, I_N and I_NN: eq. (13) on I_N's matches; 3 = paper
  double two_view_h2 = 0.25;     // weight of I_NN's own eq. (13) in that fallback; 0 = I_N alone
  double j_a_min = 0.1;          // |J_a| below this: median subset, then near-vertical lines; 0 = never
  double v_straight = 0.15;  // m/s, corridor speed of the paper
  double v_turn = 0.075;     // m/s in turns
  double turn_omega = 0.12;  // |omega| above this (rad/s) means "turning"
  double turn_exit_fraction = 0.5;  // the turn ends below this fraction of turn_omega; 1 = one threshold
  double turn_hold_s = 3.0;         // a turn lasts at least this long after |omega| > turn_omega
  double max_v = 1.2;        // Pioneer 3DX limits
  double max_omega = 5.23;   // 300 deg/s
  double accel = 0.3;        // m/s^2 ramp for v
  double camera_offset = 0.13;  // delta: camera ahead of the rotation centre (m)
};

// The obstacle governor of the control stage (control/obstacle_governor.hpp,
// control::ObstacleGovernorParams::fromConfig): the Pioneer's sonar and bumpers lower the
// navigator's command, stop before an obstacle and resume when it is gone.
struct ObstacleConfig {
  bool enabled = true;
  double slow_distance = 1.2;     // m of free way ahead below which speed is lowered
  double stop_distance = 0.45;    // m of free way the robot stops before (plus its braking distance)
  double corridor_margin = 0.10;  // m beyond the half width, either side of the swept arc
  double creep_speed = 0.05;      // m/s near the stop distance
  double deceleration = 0.3;      // m/s^2 the robot brakes with
  double reaction_time = 0.35;    // s driven before braking starts
  double resume_distance = 0.20;  // m beyond stop_distance the way must be free to resume
  double resume_delay_s = 2.0;    // s free before moving again
  double resume_accel = 0.3;      // m/s^2, the ramp after a stop
  double rotate_margin = 0.10;    // m beyond the radius that must be free to rotate in place
  double silent_timeout_s = 1.0;  // s without a reading from any front sonar: stopped
  double cone_spread = 0.5;       // fraction of the half beam width an echo is spread over
};

struct PipelineConfig {
  double deadline_s = 1.0 / 6.0;  // capture time + this = deadline of the command
  double stall_s = 0.5;           // a stage heartbeat older than this latches E_STOP
  int max_consecutive_misses = 3; // this many missed deadlines in a row latch E_STOP
  double lost_latch_s = 1.0;      // localization lost this long (not regained) latches E_STOP
  int ring_capacity = 8;          // items per inter-stage ring (power of two)
  int frame_pool_slots = 16;
  bool lock_memory = true;
  double watchdog_hz = 100.0;
  StageThreadConfig acquire;
  StageThreadConfig extract;
  StageThreadConfig match;
  StageThreadConfig control;
  StageThreadConfig watchdog;
};

struct StatusConfig {
  std::string socket = "/run/linenav/linenavd.sock";
  std::string socket_mode = "0666";  // octal; who can open the socket may view and e-stop
  int max_clients = 32;              // connections at once; a new one closes the one idle longest
  double idle_timeout_s = 10.0;      // a connection silent this long is closed
};

// The live view (pipeline/runtime/live_view.hpp, view_server.hpp): the current frame with
// its segments, the lines matched to I_N and I_NN and the key images, as an MJPEG stream
// over HTTP while repeating. Off by default; bound to the loopback address unless told.
struct ViewConfig {
  bool enabled = false;
  std::string bind = "127.0.0.1";  // IPv4 address to listen on
  int port = 8090;                 // TCP port; 0 = any free port (logged, and in `linenavctl view`)
  double max_fps = 10.0;           // frames drawn and encoded per second at most, while a viewer is connected
  int max_clients = 4;             // viewers at once; one more is answered 503 and closed
  int jpeg_quality = 75;           // 1..100
  double client_timeout_s = 5.0;   // a viewer that takes no byte for this long is dropped
};

// Who may run the operator commands (release, idle, teach, repeat, resume; anyone who can
// open the socket may use status, watch and estop) and where teach and repeat may write
// and read.
struct AccessConfig {
  std::string operator_user = "root";      // a user name or uid; empty: no user by itself
  std::string operator_group = "linenav";  // members are operators; empty: none
  bool owner_is_operator = true;           // the daemon's own uid is an operator too
  std::string path_roots;                  // colon-separated directories; empty: state.dir
};

// Where the daemon keeps state that must survive a restart (the latched emergency stop).
struct StateConfig {
  std::string dir = "/var/lib/linenav";  // empty = nothing persists
  // Every repeat leaves dir/runs/<date-time>/ (pipeline/runtime/run_log.hpp): the newest
  // runs_kept are kept (0 = no run directories), each with at most run_max_frames frames.
  int runs_kept = 20;
  int run_max_frames = 54000;  // 30 min at 30 fps; 360 bytes a frame, 19 MB reserved while repeating
};

// Teach mode: who drives and how often a frame is recorded.
struct TeachConfig {
  std::string driver = "gamepad";  // gamepad | path (the simulated world's path, scripted)
  double record_hz = 10.0;         // frames written per second, <= camera.fps
};

struct LogConfig {
  std::string level = "info";   // trace debug info warn error critical off
  std::string sink = "auto";    // auto | console | journal
  std::string file;             // optional rotating file
  int file_max_mb = 10;
  int file_count = 3;
  bool async = true;
};

struct DaemonConfig {
  std::string profile = "default";  // the top-level `profile` it started from (core/profile.hpp)
  CameraConfig camera;
  RobotConfig robot;
  GamepadConfig gamepad;
  NavigationConfig navigation;
  FeaturesConfig features;
  MatchingConfig matching;
  ControlConfig control;
  ObstacleConfig obstacle;
  PipelineConfig pipeline;
  StatusConfig status;
  ViewConfig view;
  StateConfig state;
  AccessConfig access;
  TeachConfig teach;
  LogConfig log;
  // Where the config came from and its text (loadConfig, parseConfig): what a run directory
  // records as the config used.
  std::string source_name;
  std::string source_text;
};

// Throws ConfigError.
[[nodiscard]] DaemonConfig loadConfig(const std::string& path);
[[nodiscard]] DaemonConfig parseConfig(const std::string& yaml_text, const std::string& name);
// Reads the top-level `profile` and every section from a reader; exposed for tools that embed
// the config in a file.
[[nodiscard]] DaemonConfig readConfig(YamlReader& root);
// Reads every section over `base` (a key absent from the YAML keeps base's value); no profile.
[[nodiscard]] DaemonConfig readConfig(YamlReader& root, DaemonConfig base);

}  // namespace linenav::core
