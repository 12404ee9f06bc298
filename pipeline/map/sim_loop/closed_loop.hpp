// SPDX-License-Identifier: MIT
// Teach and repeat in the simulated world, closing the loop through linenav::Navigator:
// what `linenav demo` runs and what the integration tests measure.
//
// Teach: sim::runTeach (the scripted driver on the world's centre line at the world's
// speeds) gives the robot's ground truth at the camera rate; each view is rendered there and
// fed to map::MapBuilder (online mapping), and optionally written as a recording.
// Repeat: from a start pose, at the camera rate, the view at the simulated robot's
// ground-truth pose is rendered through sim::PerturbedView (people, exposure, blur, moved
// furniture, ...), fed to the Navigator, and its (v, omega) drives sim::Unicycle until the
// Navigator stops at the end of the map, a wall is touched, localization stays lost, or a
// time limit passes. Deviations are measured against the taught trajectory (the teach run's
// ground truth), not against the world's waypoints.
#pragma once

#include <opencv2/core.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/drivers/sim/kinematics.hpp"
#include "linenav/drivers/sim/perturb.hpp"
#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/teach.hpp"
#include "linenav/drivers/sim/world.hpp"
#include "linenav/pipeline/map/map.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/navigator.hpp"

namespace linenav::sim_loop {

struct TeachOptions {
  double fps = 6.0;        // the paper's corridor teach: 1208 images over 32 m at 0.15 m/s
  double lookahead = 1.0;  // of the teach driver's pure pursuit, m: a smooth operator
  map::MapBuilderOptions builder;
  // Called for every teach frame (e.g. to write a recording); may be empty.
  std::function<void(const sim::PoseSample& truth, const cv::Mat& gray)> on_frame;
  std::function<void(int frame, double distance)> on_progress;
  // Called after each teach frame was mapped: its tracking figures and the key image it
  // caused (possibly the previous frame), for diagnostics; may be empty.
  std::function<void(const sim::PoseSample& truth, const map::TrackStats& stats, std::optional<int> key)> on_mapped;
  // Drive like a person (slow-downs, stops, jiggles; sim::PersonTeach) instead of at the
  // world's constant speeds.
  std::optional<sim::PersonTeach> person;
  // Check collisions with the robot's footprint instead of the disc.
  std::optional<sim::Footprint> footprint;
};

struct TeachResult {
  map::Map map;
  std::vector<core::Pose2> trajectory;  // ground truth per teach frame
  int frames = 0;
  double length_m = 0.0;  // driven
  double seconds = 0.0;   // wall-clock time of the teach + mapping
  bool completed = false;
  std::optional<sim::Collision> collision;
  sim::TeachResult drive;  // the driver's own figures (final pose, stops, reversals, clearance)
};

// Teach run along the world's path.
[[nodiscard]] TeachResult teach(const sim::WorldDesc& world, const core::Intrinsics& K, const sim::CameraMount& mount,
                                const TeachOptions& options);

// The Navigator options of simulated repeats: the config defaults (lambda = 1.5; with 0.5 the
// robot lags so far behind the key images in the room's turns that it loses them; h1 = 1 and
// lateral_gain = 4, see conf/linenavd.yaml).
[[nodiscard]] inline NavigatorOptions repeatNavigatorOptions() { return NavigatorOptions{}; }

struct RepeatOptions {
  core::Pose2 start;
  // Camera rate of the repeat run: a key image switch takes two frames, and in turns the
  // key images lie one or two teach frames apart, so the repeat camera must run faster.
  double fps = 20.0;
  double max_time_s = 900.0;     // simulated time limit
  double give_up_lost_s = 20.0;  // end the run when lost this long, or < 0.1 m driven in this long
  double skip_m = 3.0;           // deviation statistics start after this distance
  double converge_m = 0.05;      // |lateral| below this = converged
  double end_tolerance_m = 1.5;  // completed = stopped at the end of the map this close to its end
  sim::Perturbations perturb;
  NavigatorOptions navigator = repeatNavigatorOptions();
  std::function<void(const NavStep&, const core::Pose2& truth, double t)> on_step;
  // Collision = this footprint touching a wall, a box or a walking person (the perturbation's
  // people) on ground truth; nullopt: the world's disc against walls and boxes, as before.
  std::optional<sim::Footprint> footprint;
};

struct RepeatResult {
  std::vector<core::Pose2> trajectory;  // ground truth per frame
  std::vector<double> lateral;          // signed lateral deviation per frame, m
  int frames = 0;
  bool completed = false;       // stopped at the end of the map, near its end, touching nothing
  bool stopped_at_end = false;  // the Navigator reported end_of_map and the robot stood still
  std::optional<sim::Collision> collision;
  double distance_m = 0.0;   // driven
  double remaining_m = 0.0;  // along the taught trajectory from the stop to its end
  std::optional<double> converge_m;  // distance driven until |lateral| < converge_m first
  double lateral_mean_m = 0.0;       // of |lateral| after skip_m
  double lateral_rms_m = 0.0;
  double lateral_max_m = 0.0;
  double nav_seconds = 0.0;  // time in Navigator::feed (line extraction, matching, control)
  double render_seconds = 0.0;
  double rate_hz = 0.0;  // frames / nav_seconds
  int lost_events = 0;
  int switches = 0;
  std::string end_state;
  // Smallest distance between the robot (footprint when set, else disc) and a solid over the
  // run's frames, m.
  double min_clearance_m = 0.0;
};

// Taught trajectory -> reference path (ground truth positions, at least 5 cm apart).
[[nodiscard]] sim::Path referencePath(const std::vector<core::Pose2>& trajectory);
// The same for a teach that went back and forth (sim::PersonTeach): a position is kept only
// when it is >= 5 cm ahead of the last kept one along the direction travelled there, so the
// reference runs forward once through the jiggles and ends where the teach got farthest.
[[nodiscard]] sim::Path progressPath(const std::vector<core::Pose2>& trajectory);

// A pose `along` metres along `reference`, shifted `lateral` metres to the left and turned
// by `heading` rad.
[[nodiscard]] core::Pose2 offsetStart(const sim::Path& reference, double along, double lateral, double heading);

[[nodiscard]] RepeatResult repeat(const sim::WorldDesc& world, const core::Intrinsics& K, const sim::CameraMount& mount,
                                  const map::Map& map, const sim::Path& reference, const RepeatOptions& options);

// Open-loop probe of the control law: the camera is placed on the taught trajectory (the
// teach run's ground truth at the teach frames), optionally shifted `lateral` metres to the
// left and turned by `heading` rad, and every `stride`-th view is fed to a Navigator as if
// the robot drove there; the robot does not move by the commands. On the taught path a
// perfect law gives omega = 0, so what the law commands there is its bias; the shifted
// runs give its sensitivity to lateral offset and heading (d error / d y, d error / d psi).
struct ProbeOptions {
  double lateral = 0.0;  // m, to the left of each taught pose
  double heading = 0.0;  // rad, added to each taught heading
  int stride = 1;        // every stride-th teach frame
  double fps = 6.0;      // stamp rate of the fed frames (the teach rate)
  NavigatorOptions navigator = repeatNavigatorOptions();
  std::function<void(const NavStep&, const core::Pose2& pose, int teach_frame)> on_step;
};

struct ProbeResult {
  int frames = 0;
  int usable = 0;  // frames with a usable law while navigating
};

[[nodiscard]] ProbeResult probeTaught(const sim::WorldDesc& world, const core::Intrinsics& K,
                                      const sim::CameraMount& mount, const map::Map& map,
                                      const std::vector<core::Pose2>& taught, const ProbeOptions& options);

// Top view: walls, the taught trajectory, the key images and the repeated path.
void plotTopView(const sim::Scene& scene, const map::Map& map, const std::vector<core::Pose2>& taught,
                 const std::vector<core::Pose2>& repeated, const std::string& png_path);

}  // namespace linenav::sim_loop
