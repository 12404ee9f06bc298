// SPDX-License-Identifier: MIT
// Plays a recording back as a camera (address replay:DIR).
//
// Guarantees: the recording is validated when the camera opens (RecordingReader), so a
// missing recording.yaml, a malformed index row or a missing frame fails at once with the
// file and line at fault. Frames come out in order with the recorded ground truth; paced
// replay keeps the recorded intervals (capture_time = replay start + recorded offset on
// the steady clock, so deadlines downstream stay meaningful); End after the last frame
// unless looping.
#pragma once

#include <cstddef>
#include <string>

#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/recording.hpp"

namespace linenav::camera {

struct ReplayOptions {
  bool paced = true;
  bool loop = false;
};

class ReplayCamera final : public Camera {
 public:
  explicit ReplayCamera(const std::string& dir, ReplayOptions options = {});

  // stop() pauses the replay; start() resumes it with the next frame due at once and the
  // recorded intervals kept from there.
  void start() override;
  void stop() noexcept override { stopped_ = true; }
  [[nodiscard]] GrabResult grab(cv::Mat& out, core::Duration timeout) override;
  [[nodiscard]] const core::Intrinsics& intrinsics() const override { return reader_.meta().intrinsics; }
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] CameraCounters counters() const override { return counters_; }
  [[nodiscard]] const RecordingReader& recording() const noexcept { return reader_; }

 private:
  RecordingReader reader_;
  ReplayOptions options_;
  std::size_t next_ = 0;
  core::Timestamp start_{};
  std::int64_t loop_offset_ns_ = 0;
  CameraCounters counters_;
  bool stopped_ = false;
};

}  // namespace linenav::camera
