// SPDX-License-Identifier: MIT
// The simulated Pioneer's sonar: what each transducer of the robot model hears from the
// world's obstacle segments (walls, furniture, people), and the order in which ARCOS fires
// them.
//
// The echo model, per transducer (position and beam axis from pioneer::ModelParams):
// - the beam is a cone of the model's width; a surface returns an echo along a ray of the
//   cone when the ray's incidence (angle to the surface normal) is at most specular_angle,
//   otherwise it is a specular miss (the sound bounces away). For a flat segment the ray
//   nearest the normal is the closest hit, so the candidates are exact: the foot of the
//   perpendicular when it lies inside the cone, and the points where the two cone edges
//   cross the segment;
// - a segment's ends (wall corners, box edges) echo from any direction inside the cone;
// - segments whose `what` starts with "person" are diffuse: any incidence echoes;
// - the reading is the nearest echo, plus Gaussian noise of sd noise_sd + noise_rel * r,
//   clamped to [min_range, max_range) and quantised to the mm; no echo, or a random miss
//   (miss_probability), reads max_range, as a Pioneer reports an empty beam.
// Occlusion is not modelled beyond "the nearest echo wins".
//
// Firing: each array (front: indices [0, front_count), rear: the rest) fires its next
// transducer every fire_period, the two arrays at the same time, so a ring of eight is
// refreshed every 8 * fire_period (320 ms at ARCOS's 40 ms default).
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/types.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

struct SonarModelParams {
  double specular_angle = 40.0 * 3.14159265358979 / 180.0;     // rad, largest incidence that echoes
  double min_range = 0.10;                                     // m, ring-down: nearer objects read this
  double noise_sd = 0.01;                                      // m
  double noise_rel = 0.01;                                     // fraction of the range added to noise_sd
  double miss_probability = 0.0;                               // per reading, a lost echo (reads max range)
  core::Duration fire_period = std::chrono::milliseconds(40);  // per array
};

class SonarModel {
 public:
  // Beam width, max range, transducers and arrays from the robot model.
  SonarModel(const pioneer::ModelParams& model, SonarModelParams params);

  [[nodiscard]] std::size_t count() const noexcept { return transducers_.size(); }
  [[nodiscard]] const SonarModelParams& params() const noexcept { return params_; }
  [[nodiscard]] double maxRange() const noexcept { return max_range_; }

  // Noiseless distance from transducer i at robot pose `pose` to the nearest echo, or
  // nullopt when nothing echoes within max range.
  [[nodiscard]] std::optional<double> echo(std::size_t i, const core::Pose2& pose,
                                           std::span<const Segment2> obstacles) const;
  // What the transducer reports (m): the echo with noise, misses and limits applied.
  [[nodiscard]] double measure(std::size_t i, const core::Pose2& pose, std::span<const Segment2> obstacles,
                               std::mt19937& rng) const;

  // The transducers fired at one firing instant (one per array), advancing the sequence.
  struct Firing {
    std::size_t count = 0;
    std::size_t index[2] = {0, 0};
  };
  [[nodiscard]] Firing fireNext() noexcept;

 private:
  std::vector<pioneer::SonarTransducer> transducers_;
  SonarModelParams params_;
  double half_cone_ = 0.0;
  double max_range_ = 5.0;
  std::size_t front_count_ = 8;
  std::size_t next_front_ = 0;
  std::size_t next_rear_ = 0;
};

}  // namespace linenav::sim
