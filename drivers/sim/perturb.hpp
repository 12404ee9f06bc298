// SPDX-License-Identifier: MIT
// Perturbations of the simulated world between teach and repeat, each seeded and
// configurable, and the view that applies them: sensor noise, global exposure change and
// drift, dead light panels (the panel goes dark and its surroundings dim), motion blur from
// the robot's own motion, vignetting, people walking across the path, furniture moved,
// added or removed, doors opened or closed.
//
// Guarantees: the same seed, world and sequence of poses give the same frames; an unknown
// or malformed item in a perturbation list is a std::invalid_argument naming the item; a
// box id that the world does not have is an error, not silently ignored.
//
// List syntax (comma-separated, e.g. for `linenav sim record --perturb`):
//   noise=SIGMA            gray levels of Gaussian sensor noise
//   exposure=GAIN          global gain (1 = unchanged)
//   drift=AMPLITUDE        slow sinusoidal exposure change (fraction, period 20 s)
//   dead_light=I[:J...]    light panels (index in the world file) that are off
//   blur=SECONDS           exposure time for motion blur
//   vignette=FRACTION      brightness lost in the image corners
//   people=N               people walking across the path
//   remove=ID[:ID...]      boxes removed
//   move=ID:DX:DY          box moved by (DX, DY) m (repeat the item for several boxes)
//   add=N                  N boxes added against the walls
//   doors=open|close|toggle
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "linenav/drivers/sim/pose_channel.hpp"
#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

struct Perturbations {
  std::uint64_t seed = 1;
  double noise_sigma = 0.0;
  double exposure = 1.0;
  double drift = 0.0;
  std::vector<int> dead_lights;
  double blur_s = 0.0;
  int blur_samples = 5;
  double vignette = 0.0;
  int people = 0;
  double people_speed = 0.7;  // m/s
  std::vector<std::string> remove;
  std::vector<std::pair<std::string, Eigen::Vector2d>> move;
  int add_boxes = 0;
  std::string doors;  // "", open, close, toggle

  [[nodiscard]] bool imageEffects() const noexcept {
    return noise_sigma > 0 || exposure != 1.0 || drift != 0.0 || blur_s > 0 || vignette > 0;
  }
};

[[nodiscard]] Perturbations parsePerturbations(const std::string& list, std::uint64_t seed = 1);

// Furniture and door edits applied to a world description.
[[nodiscard]] WorldDesc applyWorldEdits(WorldDesc world, const Perturbations& p);

// Renders a perturbed world. One thread at a time.
class PerturbedView {
 public:
  PerturbedView(const WorldDesc& world, Perturbations p, core::Intrinsics intrinsics = defaultIntrinsics(),
                CameraMount mount = {});

  // The frame seen from sample.pose at simulated time sample.time_s, blurred along
  // sample.velocity when blur is on. CV_8UC1, written in place when `out` is sized.
  void render(const PoseSample& sample, cv::Mat& out);
  // The same in colour (CV_8UC3, BGR).
  void renderColour(const PoseSample& sample, cv::Mat& out);

  [[nodiscard]] Renderer& renderer() noexcept { return *renderer_; }
  [[nodiscard]] const Scene& scene() const noexcept { return renderer_->scene(); }
  [[nodiscard]] const Perturbations& perturbations() const noexcept { return p_; }
  // The people's footprints at time t (for plots and collision-free checks).
  [[nodiscard]] std::vector<BoxDesc> people(double t) const;
  // People standing in the world besides that crowd (SimulatedPioneer::setPeople reaches
  // the camera that follows it this way), drawn from the next frame on, occluding what is
  // behind them.
  void setStandingPeople(std::vector<BoxDesc> people);

 private:
  Perturbations p_;
  std::unique_ptr<Renderer> renderer_;
  std::vector<double> people_along_;  // where each person crosses the path, m
  std::vector<double> people_phase_;
  std::vector<BoxDesc> standing_;
  bool standing_changed_ = false;
  const cv::Mat1f& radiance(const PoseSample& sample);
  cv::Mat1f accum_;
  cv::Mat3f colour_;
  cv::Mat1f vignette_;
  cv::Mat1f noise_;
  cv::RNG rng_;
};

}  // namespace linenav::sim
