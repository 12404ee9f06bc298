// Teach and repeat in the simulated world, closing the loop through linenav::Navigator:
// what `linenav demo` runs and what the integration tests measure.
//
// Teach: a driver follows the world's centre line at the world's speeds; each camera frame
// is rendered at the robot's ground-truth pose and fed to map::MapBuilder (online mapping).
// Repeat: from a start pose, at the camera rate, the view at the simulated robot's
// ground-truth pose is rendered (with the chosen perturbations), fed to the Navigator, and
// its (v, omega) drives sim::Unicycle until the Navigator stops at the end of the map, a
// wall is touched, or a time limit passes. Deviations are measured against the taught
// trajectory (ground truth of the teach run), not against the world's waypoints.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/drivers/sim/kinematics.hpp"
#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"
#include "linenav/pipeline/map/map.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/navigator.hpp"

namespace linenav::sim_loop {

struct TeachOptions {
  double fps = 6.0;  // the paper's corridor teach: 1208 images over 32 m at 0.15 m/s
  map::MapBuilderOptions builder;
  // Called for every teach frame (e.g. to write a recording); may be empty.
  std::function<void(int frame, double t, const core::Pose2& truth, core::VelocityCommand cmd, const cv::Mat& gray)>
      on_frame;
  std::function<void(int frame, double along, double length)> on_progress;
};

struct TeachResult {
  map::Map map;
  std::vector<core::Pose2> trajectory;  // ground truth per teach frame
  int frames = 0;
  double length_m = 0.0;     // driven
  double seconds = 0.0;      // wall-clock time of the teach + mapping
  std::optional<sim::Collision> collision;
};

// Teach run along the scene's path. Throws std::runtime_error if the driver fails to reach
// the end (a broken world).
[[nodiscard]] TeachResult teach(const sim::Scene& scene, const core::Intrinsics& K, const sim::CameraMount& mount,
                                const TeachOptions& options);

// Appearance changes between teach and repeat, each seeded.
struct Perturbations {
  double gain = 1.0;          // global exposure factor (0.7 .. 1.3 for +-30 %)
  double blur_px = 0.0;       // motion blur length along the image x axis, px (0 = none)
  double noise_sigma = 0.0;   // additive Gaussian noise, grey levels
  int people = 0;             // people crossing the corridor ahead of the robot
  std::uint32_t seed = 1;
};

struct RepeatOptions {
  core::Pose2 start;
  double fps = 10.0;          // camera rate of the repeat run
  double max_time_s = 600.0;  // simulated time limit
  double give_up_lost_s = 20.0;  // end the run when localization stays lost this long
  double skip_m = 3.0;        // deviation statistics start after this distance
  double converge_m = 0.05;   // |lateral| below this = converged
  Perturbations perturb;
  NavigatorOptions navigator;
  std::function<void(const NavStep&, const core::Pose2& truth, double t)> on_step;
};

struct RepeatResult {
  std::vector<core::Pose2> trajectory;  // ground truth per frame
  std::vector<double> lateral;          // signed lateral deviation per frame, m
  int frames = 0;
  bool completed = false;      // stopped by the end of the map within end_tolerance of the end
  bool stopped_at_end = false; // the Navigator reported end_of_map and v reached 0
  std::optional<sim::Collision> collision;
  double distance_m = 0.0;     // driven
  double remaining_m = 0.0;    // along the taught trajectory from the stop to its end
  std::optional<double> converge_m;  // distance driven until |lateral| < converge_m first
  double lateral_mean_m = 0.0;  // of |lateral| after skip_m
  double lateral_rms_m = 0.0;
  double lateral_max_m = 0.0;
  double nav_seconds = 0.0;     // time in Navigator::feed
  double render_seconds = 0.0;
  double rate_hz = 0.0;         // frames / nav_seconds
  int lost_events = 0;
  int switches = 0;
  std::string end_state;
};

// Taught trajectory -> reference path (ground truth positions, decimated to >= 5 cm steps).
[[nodiscard]] sim::Path referencePath(const std::vector<core::Pose2>& trajectory);

// A start pose `along` metres along `reference`, shifted `lateral` metres to the left and
// turned by `heading` rad.
[[nodiscard]] core::Pose2 offsetStart(const sim::Path& reference, double along, double lateral, double heading);

[[nodiscard]] RepeatResult repeat(const sim::Scene& scene, const core::Intrinsics& K, const sim::CameraMount& mount,
                                  const map::Map& map, const sim::Path& reference, const RepeatOptions& options);

// The world with furniture moved between teach and repeat: every box shifted by `shift`
// metres along its longer horizontal side, alternately forward and back, and turned by
// `yaw` rad.
[[nodiscard]] sim::WorldDesc moveFurniture(sim::WorldDesc world, double shift, double yaw);

// Top view: walls, the taught trajectory, the key images and the repeated path.
void plotTopView(const sim::Scene& scene, const map::Map& map, const std::vector<core::Pose2>& taught,
                 const std::vector<core::Pose2>& repeated, const std::string& png_path);

}  // namespace linenav::sim_loop
