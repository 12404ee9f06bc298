// SPDX-License-Identifier: MIT
// ReplayCamera: frames of a recording, in order, optionally at the recorded pace.
#include "linenav/drivers/camera/replay_camera.hpp"

#include <cstdio>

namespace linenav::camera {

ReplayCamera::ReplayCamera(const std::string& dir, ReplayOptions options) : reader_(dir), options_(options) {
  if (reader_.size() == 0) throw RecordingError(dir + ": recording has no frames");
}

void ReplayCamera::start() {
  if (stopped_ && start_ != core::Timestamp{} && next_ < reader_.size()) {
    const std::int64_t offset_ns =
        reader_.rows()[next_].capture_ns - reader_.rows().front().capture_ns + loop_offset_ns_;
    start_ = core::now() - core::Duration(offset_ns);
  }
  stopped_ = false;
}

GrabResult ReplayCamera::grab(cv::Mat& out, core::Duration timeout) {
  GrabResult r;
  if (stopped_) {
    core::sleepUntil(core::now() + timeout);
    ++counters_.timeouts;
    return r;  // Timeout
  }
  if (next_ >= reader_.size()) {
    if (!options_.loop) {
      r.status = GrabResult::Status::End;
      return r;
    }
    const auto& rows = reader_.rows();
    const std::int64_t span = rows.back().capture_ns - rows.front().capture_ns;
    const std::int64_t step = rows.size() > 1 ? span / static_cast<std::int64_t>(rows.size() - 1) : 0;
    loop_offset_ns_ += span + step;
    next_ = 0;
  }
  const RecordingRow& row = reader_.rows()[next_];
  const core::Timestamp now = core::now();
  if (start_ == core::Timestamp{}) start_ = now;
  const core::Timestamp due =
      start_ + core::Duration(row.capture_ns - reader_.rows().front().capture_ns + loop_offset_ns_);
  if (options_.paced) {
    if (due > now + timeout) {
      core::sleepUntil(now + timeout);
      r.status = GrabResult::Status::Timeout;
      ++counters_.timeouts;
      return r;
    }
    core::sleepUntil(due);
  }
  try {
    reader_.frame(next_, out);
  } catch (const RecordingError& e) {
    ++counters_.failed;
    r.status = GrabResult::Status::Lost;
    r.error = e.what();
    return r;
  }
  r.capture_time = options_.paced ? due : core::now();
  r.receive_time = core::now();
  r.sequence = static_cast<std::uint64_t>(row.frame);
  r.ground_truth = row.ground_truth;
  r.status = GrabResult::Status::Ok;
  ++counters_.completed;
  ++next_;
  return r;
}

std::string ReplayCamera::describe() const {
  const RecordingMeta& m = reader_.meta();
  char buf[256];
  std::snprintf(buf, sizeof buf, "replay of %s (%zu frames, %dx%d, recorded from %s%s)", reader_.dir().c_str(),
                reader_.size(), m.intrinsics.width, m.intrinsics.height, m.source.c_str(), options_.paced ? ", paced" : "");
  return buf;
}

}  // namespace linenav::camera
