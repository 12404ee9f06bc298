// A single-writer, many-reader snapshot of the simulated robot's state, so a simulated
// Pioneer (or a closed-loop test) can move the robot while a SimCamera on another thread
// renders from wherever the robot is now.
//
// Guarantees: publish() never blocks and never allocates; latest() returns a sample that was
// published as a whole (a seqlock: readers retry while a write is in progress; every field
// is an atomic, so there is no data race even when they do). One writer at a time.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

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
  explicit PoseChannel(const PoseSample& initial = {}) noexcept { publish(initial); }

  void publish(const PoseSample& s) noexcept {
    const std::array<double, kFields> v = {s.pose.x, s.pose.y, s.pose.theta, s.velocity.v, s.velocity.omega,
                                          s.odometry.x, s.odometry.y, s.odometry.theta, s.time_s};
    const std::uint64_t seq = seq_.load(std::memory_order_relaxed);
    seq_.store(seq + 1, std::memory_order_relaxed);  // odd: write in progress
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kFields; ++i) fields_[i].store(v[i], std::memory_order_relaxed);
    seq_.store(seq + 2, std::memory_order_release);
  }

  [[nodiscard]] PoseSample latest() const noexcept {
    std::array<double, kFields> v{};
    for (;;) {
      const std::uint64_t before = seq_.load(std::memory_order_acquire);
      if (before & 1u) continue;
      for (std::size_t i = 0; i < kFields; ++i) v[i] = fields_[i].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == before) break;
    }
    return PoseSample{{v[0], v[1], v[2]}, {v[3], v[4]}, {v[5], v[6], v[7]}, v[8]};
  }

 private:
  static constexpr std::size_t kFields = 9;
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<double>, kFields> fields_{};
};

// The process-wide channel behind the camera address `sim:WORLD`: whoever simulates the
// robot in this process (the simulated Pioneer) publishes its pose here.
[[nodiscard]] PoseChannel& defaultPoseChannel() noexcept;

}  // namespace linenav::sim
