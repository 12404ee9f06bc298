// SPDX-License-Identifier: MIT
// SimCamera: renders the simulated world at the pose source's current robot pose.
#include "linenav/drivers/sim/camera/sim_camera.hpp"

#include <cmath>
#include <cstdio>

namespace linenav::sim {

SimCamera::SimCamera(const WorldDesc& world, PoseSource source, SimCameraOptions options)
    : world_name_(world.name),
      source_(std::move(source)),
      options_(std::move(options)),
      view_(world, options_.perturb, options_.intrinsics, options_.mount) {
  if (!source_) throw camera::CameraError("sim:" + world.name + ": no pose source");
  if (!(options_.fps > 0.0)) throw camera::CameraError("sim:" + world.name + ": fps must be > 0");
}

SimCamera::SimCamera(const WorldDesc& world, const PoseChannel& channel, SimCameraOptions options)
    : SimCamera(
          world, [&channel] { return channel.latest(); }, std::move(options)) {}

camera::GrabResult SimCamera::grab(cv::Mat& out, core::Duration timeout) {
  camera::GrabResult r;
  if (stopped_) {
    core::sleepUntil(core::now() + timeout);
    ++counters_.timeouts;
    return r;  // Timeout
  }
  if (options_.paced) {
    const core::Timestamp now = core::now();
    if (next_due_ == core::Timestamp{}) next_due_ = now;
    if (next_due_ > now + timeout) {
      core::sleepUntil(now + timeout);
      r.status = camera::GrabResult::Status::Timeout;
      ++counters_.timeouts;
      return r;
    }
    core::sleepUntil(next_due_);
    const core::Duration period = core::fromSeconds(1.0 / options_.fps);
    next_due_ += period;
    // After a long pause, restart the schedule rather than delivering a burst.
    if (next_due_ < core::now()) {
      next_due_ = core::now() + period;
      ++counters_.underruns;
    }
  }
  if (people_.version) {
    const std::uint64_t version = people_.version();
    if (version != people_seen_) {
      people_seen_ = version;
      view_.setStandingPeople(people_.people());
    }
  }
  r.capture_time = core::now();
  const PoseSample sample = source_();
  if (options_.colour) {
    view_.renderColour(sample, out);
  } else {
    view_.render(sample, out);
  }
  r.receive_time = core::now();
  r.status = camera::GrabResult::Status::Ok;
  r.sequence = sequence_++;
  r.ground_truth = sample.pose;
  ++counters_.completed;
  return r;
}

std::string SimCamera::describe() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "simulated camera in world '%s', %dx%d %s, fx %.1f, %s %.1f fps", world_name_.c_str(),
                options_.intrinsics.width, options_.intrinsics.height, options_.colour ? "colour" : "gray",
                options_.intrinsics.fx, options_.paced ? "paced at" : "unpaced, nominal", options_.fps);
  return buf;
}

TeachRecordingResult recordTeachRun(const TeachRecording& spec) {
  const WorldDesc world = loadWorld(findWorld(spec.world));
  PerturbedView view(world, parsePerturbations(spec.perturb, spec.teach.seed), spec.intrinsics, spec.mount);
  camera::RecordingWriter writer(spec.dir);
  cv::Mat image;
  TeachRecordingResult out;
  out.run = runTeach(view.scene(), spec.teach, [&](const TeachFrame& f) {
    view.render(f.sample, image);
    camera::RecordingRow row;
    row.capture_ns = static_cast<std::int64_t>(std::llround(f.sample.time_s * 1e9));
    row.odometry = f.sample.odometry;
    row.v = f.measured.v;
    row.omega = f.measured.omega;
    row.ground_truth = f.sample.pose;
    writer.write(image, row);
    if (spec.progress) spec.progress(writer.frames(), f.sample.time_s);
    return true;
  });
  out.frames = writer.frames();
  if (out.run.collision || out.run.timed_out) return out;
  camera::RecordingMeta meta;
  meta.intrinsics = spec.intrinsics;
  meta.source = "sim:" + world.name;
  meta.world = world.name;
  meta.seed = spec.teach.seed;
  meta.rate_hz = spec.teach.rate_hz;
  meta.perturb = spec.perturb;
  meta.camera_height = spec.mount.height;
  meta.camera_delta = spec.mount.delta;
  meta.camera_tilt = spec.mount.tilt;
  writer.finish(meta);
  out.finished = true;
  return out;
}

}  // namespace linenav::sim
