// SPDX-License-Identifier: MIT
// The simulated camera: a camera::Camera that renders the simulated world from wherever
// the robot is, so the daemon, the tests and the demo run the real acquisition path.
//
// Guarantees:
// - grab() asks the pose source for the robot's state at capture time, renders that view
//   (with the configured perturbations) into `out` in place, stamps capture_time with the
//   steady clock just before rendering and fills ground_truth with the pose rendered.
// - Paced (the default) it delivers at most `fps` frames per second on absolute deadlines
//   and returns Timeout when the next frame is not due within the timeout; unpaced it
//   renders on every call (tests, offline recording).
// - People set on its source (setPeopleSource) are in the frame rendered after the change.
// - It never returns End or Lost: the world does not run out.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/sim/perturb.hpp"
#include "linenav/drivers/sim/pose_channel.hpp"
#include "linenav/drivers/sim/teach.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

using PoseSource = std::function<PoseSample()>;

struct SimCameraOptions {
  core::Intrinsics intrinsics = defaultIntrinsics();
  CameraMount mount;
  Perturbations perturb;
  double fps = 30.0;
  bool paced = true;
  bool colour = false;  // CV_8UC3 BGR frames instead of gray
};

class SimCamera final : public camera::Camera {
 public:
  SimCamera(const WorldDesc& world, PoseSource source, SimCameraOptions options = {});
  // Follows a pose channel (e.g. defaultPoseChannel(), fed by the simulated Pioneer).
  SimCamera(const WorldDesc& world, const PoseChannel& channel, SimCameraOptions options = {});

  // start() restarts the frame schedule from now (no burst after a pause); stopped, grab()
  // renders nothing and returns Timeout.
  void start() override {
    stopped_ = false;
    next_due_ = {};
  }
  void stop() noexcept override { stopped_ = true; }
  [[nodiscard]] camera::GrabResult grab(cv::Mat& out, core::Duration timeout) override;
  [[nodiscard]] const core::Intrinsics& intrinsics() const override { return options_.intrinsics; }
  [[nodiscard]] int imageType() const override { return options_.colour ? CV_8UC3 : CV_8UC1; }
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] camera::CameraCounters counters() const override { return counters_; }

  [[nodiscard]] PerturbedView& view() noexcept { return view_; }

  // People standing in the world, drawn in every frame after they changed: `version` is
  // read before each frame (cheap, lock-free in the simulated Pioneer), `people` only when
  // it differs from the last one seen. cameraFollowing wires the simulated Pioneer's.
  struct PeopleSource {
    std::function<std::uint64_t()> version;
    std::function<std::vector<BoxDesc>()> people;
  };
  void setPeopleSource(PeopleSource source) { people_ = std::move(source); }

 private:
  std::string world_name_;
  PoseSource source_;
  SimCameraOptions options_;
  PerturbedView view_;
  core::Timestamp next_due_{};
  std::uint64_t sequence_ = 0;
  camera::CameraCounters counters_;
  bool stopped_ = false;
  PeopleSource people_;
  std::uint64_t people_seen_ = 0;
};

// A teach run recorded to disk: drives the world's centre line (runTeach), renders every
// frame with the perturbations and writes a recording (frames, index with odometry and
// ground truth, recording.yaml last). A run that collides or times out is left without
// recording.yaml, so it is refused as incomplete; the result says why.
struct TeachRecording {
  std::string dir;
  std::string world;  // name or file, as findWorld() takes it
  TeachOptions teach;
  std::string perturb;  // perturbation list (perturb.hpp)
  core::Intrinsics intrinsics = defaultIntrinsics();
  CameraMount mount;
  // Called after each frame is written (progress reports); may be empty.
  std::function<void(std::int64_t frames, double time_s)> progress;
};
struct TeachRecordingResult {
  TeachResult run;
  std::int64_t frames = 0;
  bool finished = false;  // recording.yaml written
};
[[nodiscard]] TeachRecordingResult recordTeachRun(const TeachRecording& spec);

}  // namespace linenav::sim
