// SPDX-License-Identifier: MIT
// The one face every camera shows the pipeline: Aravis (GigE/USB3 Vision), V4L2, a
// recording replay and the simulated camera all implement Camera, so the daemon, the bench
// tests and the demo run the same acquisition code whatever is behind it.
//
// Contract of grab():
// - It writes the next frame into `out`. When `out` already has the camera's size and type
//   (8-bit gray CV_8UC1 unless the camera says otherwise) it must be written in place, never
//   reallocated: the acquisition stage passes a header onto FramePool memory.
// - It waits at most `timeout`; Timeout is not an error, Lost is (the device vanished or
//   stopped delivering and could not be recovered), End means a finite source is exhausted.
//
// Lifecycle, read like pioneer::Robot's connect()/disconnect(): a camera is open once it is
// constructed (address resolved, device found and configured, errors thrown there);
// start() makes it deliver, stop() makes it stop delivering and release what delivery holds
// (a stream, a schedule); start() may follow again. Both are idempotent, stop() never
// throws, and grab() on a stopped camera returns Timeout after `timeout`. Whoever opens a
// camera starts it (drivers/devices does, as it connects the robot); the pipeline stages
// only grab. The default start() and stop() do nothing: they suit a camera that delivers
// from open on and holds nothing to release; a driver that does hold something overrides
// both. The owner calls them while no thread grabs.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "linenav/core/clock.hpp"
#include "linenav/core/types.hpp"

namespace linenav::camera {

class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct GrabResult {
  enum class Status { Ok, Timeout, End, Lost };
  Status status = Status::Timeout;
  core::Timestamp capture_time{};           // steady clock, best estimate of exposure time
  core::Timestamp receive_time{};           // steady clock, when the host had the whole frame
  std::uint64_t sequence = 0;               // frame counter of the source
  std::optional<core::Pose2> ground_truth;  // robot pose, for simulated and recorded sources
  std::string error;                        // why, for Lost

  [[nodiscard]] bool ok() const noexcept { return status == Status::Ok; }
};

struct CameraCounters {
  std::uint64_t completed = 0;
  std::uint64_t failed = 0;
  std::uint64_t underruns = 0;
  std::uint64_t timeouts = 0;
};

class Camera {
 public:
  virtual ~Camera() = default;
  Camera() = default;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  // See the lifecycle above. Throws CameraError when delivery cannot start.
  virtual void start() {}
  virtual void stop() noexcept {}

  [[nodiscard]] virtual GrabResult grab(cv::Mat& out, core::Duration timeout) = 0;
  // Intrinsics of the images grab() returns (after any undistortion the camera applies).
  [[nodiscard]] virtual const core::Intrinsics& intrinsics() const = 0;
  // OpenCV type of the frames (CV_8UC1 by default).
  [[nodiscard]] virtual int imageType() const { return CV_8UC1; }
  // One line for logs and `linenav camera info`: model, address, resolution, rate.
  [[nodiscard]] virtual std::string describe() const = 0;
  [[nodiscard]] virtual CameraCounters counters() const { return {}; }
};

// Opens a real camera by its address (docs/architecture.md, "Device addresses"):
//   aravis:ID-OR-IP, v4l2:/dev/videoN, replay:RECORDING-DIR
// The stand-ins' schemes (sim:WORLD) are added by drivers/devices, which is what tools and
// the daemon open devices through. Throws CameraError naming the address and what is wrong.
struct OpenOptions {
  int width = 640;
  int height = 480;
  double fps = 30.0;
  std::string calibration;  // OpenCV calibration file, if any
};
[[nodiscard]] std::unique_ptr<Camera> openCamera(const std::string& uri, const OpenOptions& options = {});

// Splits "scheme:rest"; throws CameraError when there is no scheme.
struct CameraUri {
  std::string scheme;
  std::string target;
};
[[nodiscard]] CameraUri parseCameraUri(const std::string& uri);

}  // namespace linenav::camera
