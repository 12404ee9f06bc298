// SPDX-License-Identifier: MIT
// A single-writer, many-reader snapshot of the simulated robot's state, so a simulated
// Pioneer (or a closed-loop test) can move the robot while a SimCamera on another thread
// renders from wherever the robot is now.
//
// Guarantees: publish() never blocks and never allocates; latest() returns a sample that was
// published as a whole (core::Seqlock). One writer at a time.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "linenav/core/seqlock.hpp"
#include "linenav/core/types.hpp"

namespace linenav::sim {

struct PoseSample {
  core::Pose2 pose;              // ground truth, world frame
  core::VelocityCommand velocity;  // actual (v, omega), for motion blur
  core::Pose2 odometry;          // what the wheel encoders say
  double time_s = 0.0;           // simulated time of the sample
};

class PoseChannel {
 public:
  explicit PoseChannel(const PoseSample& initial = {}) noexcept : lock_(initial) {}

  void publish(const PoseSample& s) noexcept { lock_.store(s); }
  [[nodiscard]] PoseSample latest() const noexcept { return lock_.load(); }

 private:
  core::Seqlock<PoseSample> lock_;
};

// The process-wide channel behind the camera address `sim:WORLD`: whoever simulates the
// robot in this process (the simulated Pioneer) publishes its pose here.
[[nodiscard]] PoseChannel& defaultPoseChannel() noexcept;

}  // namespace linenav::sim
