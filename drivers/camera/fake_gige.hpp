// SPDX-License-Identifier: MIT
// A GigE Vision camera in this process, serving frames from any frame source through
// Aravis's ArvGvFakeCamera on a local interface (127.0.0.1 by default).
//
// The simulated world's rendered frames (or a test pattern) go out as real GVCP/GVSP
// packets and are acquired by AravisCamera exactly as on the robot: the HIL bench sets the
// camera URI to aravis:127.0.0.1.
//
// The source is called on the fake camera's thread once per frame with a cv::Mat wrapping
// the outgoing buffer (CV_8UC1 for Mono8 and 8-bit Bayer, CV_16UC1 for Mono16, CV_8UC3 for
// RGB8), sized as the client configured it; it must fill it in place. `frame_index` is the
// GigE Vision frame id the client sees as GrabResult::sequence (1..65535, wrapping). Only one GigE Vision
// device can listen on an address's GVCP port (3956); a second one is refused.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "linenav/drivers/camera/camera.hpp"

namespace linenav::camera {

using FrameSource = std::function<void(cv::Mat& frame, std::uint64_t frame_index)>;

struct FakeGigeOptions {
  std::string address = "127.0.0.1";  // interface name or IPv4 address to listen on
  std::string serial = "LINENAV01";
  std::string genicam_file;  // empty = Aravis's built-in fake camera description
  int width = 640;           // initial region (the client may change it)
  int height = 480;
  double fps = 30.0;  // initial rate (the client may change it)
};

class FakeGigeCamera {
 public:
  // Starts listening; throws CameraError when the address has no interface or its GVCP
  // port is taken.
  FakeGigeCamera(FakeGigeOptions options, FrameSource source);
  ~FakeGigeCamera();
  FakeGigeCamera(const FakeGigeCamera&) = delete;
  FakeGigeCamera& operator=(const FakeGigeCamera&) = delete;

  [[nodiscard]] const std::string& address() const noexcept { return options_.address; }
  // Frames handed to the network so far.
  [[nodiscard]] std::uint64_t framesServed() const noexcept { return served_.load(std::memory_order_relaxed); }
  // The ArvFakeCamera, for tests that poke registers (opaque here to keep Aravis out of
  // the header).
  [[nodiscard]] void* fakeCamera() const noexcept;

  struct Impl;

 private:
  FakeGigeOptions options_;
  FrameSource source_;
  std::atomic<std::uint64_t> served_{0};
  std::unique_ptr<Impl> impl_;
};

// A FrameSource that takes each frame from another camera (the simulated camera, a
// replay): grab() into the outgoing buffer when the sizes match, else grab and resize.
// A frame that does not come within `timeout` is sent black and counted in `*misses`.
// The camera must deliver 8-bit gray; it is only used from the fake camera's thread.
[[nodiscard]] FrameSource frameSourceFrom(std::shared_ptr<Camera> camera,
                                          std::chrono::nanoseconds timeout = std::chrono::milliseconds(200),
                                          std::shared_ptr<std::atomic<std::uint64_t>> misses = nullptr);

// True when nothing listens on ADDRESS:3956 (UDP) so a fake camera could start there.
[[nodiscard]] bool gvcpPortFree(const std::string& ipv4_address);

}  // namespace linenav::camera
