// SPDX-License-Identifier: MIT
// The Aravis objects of one connection of an AravisCamera, shared by the two halves of its
// implementation: aravis_open.cpp finds, configures and starts a device (discovery, pixel
// format, region, rate, exposure, gain, GigE transport, the stream and its buffers);
// aravis_camera.cpp runs it (grab, clock mapping, loss, reconnection). Internal to
// linenav::camera: nothing outside drivers/camera includes it.
#pragma once

#include <arv.h>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "linenav/drivers/camera/aravis_camera.hpp"

namespace linenav::camera::aravis {

// Owns a GError and turns it into a CameraError that names the camera and the step.
class Gerr {
 public:
  Gerr() = default;
  Gerr(const Gerr&) = delete;
  Gerr& operator=(const Gerr&) = delete;
  ~Gerr() { clear(); }
  GError** out() {
    clear();
    return &error_;
  }
  [[nodiscard]] bool failed() const noexcept { return error_ != nullptr; }
  [[nodiscard]] std::string message() const { return error_ != nullptr ? error_->message : ""; }
  void clear() noexcept {
    if (error_ != nullptr) g_error_free(error_);
    error_ = nullptr;
  }

 private:
  GError* error_ = nullptr;
};

inline std::string prefix(const AravisConfig& c) {
  return "camera aravis:" + c.address + ": ";
}

inline void throwIf(Gerr& e, const AravisConfig& c, const std::string& step) {
  if (e.failed()) throw CameraError(prefix(c) + step + ": " + e.message());
}

// One ArvBuffer of the pool: the stream thread notes when it finished the frame.
struct BufferSlot {
  std::atomic<std::uint64_t> frame_id{0};
  std::atomic<std::int64_t> done_ns{0};
};

// The stream thread's callback: notes each finished buffer's frame id and time in its slot.
void onStreamEvent(void* user_data, ArvStreamCallbackType type, ArvBuffer* buffer);

// GenICam 8-bit Bayer names -> OpenCV conversion codes. OpenCV names a pattern by the
// second row's colours, so GenICam's RG is OpenCV's BG and so on.
inline int bayerToGrayCode(ArvPixelFormat f) {
  switch (f) {
    case ARV_PIXEL_FORMAT_BAYER_RG_8:
      return cv::COLOR_BayerBG2GRAY;
    case ARV_PIXEL_FORMAT_BAYER_GR_8:
      return cv::COLOR_BayerGB2GRAY;
    case ARV_PIXEL_FORMAT_BAYER_GB_8:
      return cv::COLOR_BayerGR2GRAY;
    case ARV_PIXEL_FORMAT_BAYER_BG_8:
      return cv::COLOR_BayerRG2GRAY;
    default:
      return -1;
  }
}

}  // namespace linenav::camera::aravis

namespace linenav::camera {

struct AravisCamera::Device {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  std::vector<aravis::BufferSlot> slots;
  std::atomic<bool> control_lost{false};
  gulong control_lost_handler = 0;
  bool acquiring = false;
  ArvPixelFormat pixel_format = 0;

  explicit Device(std::size_t n) : slots(n) {}
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  static void onControlLost(ArvDevice* /*device*/, gpointer user_data) {
    static_cast<Device*>(user_data)->control_lost.store(true, std::memory_order_release);
  }

  // `reachable` false skips the stop command: a vanished device would only make it wait
  // through its GVCP retries.
  void close(bool reachable) noexcept {
    if (camera != nullptr && acquiring && reachable) arv_camera_stop_acquisition(camera, nullptr);
    acquiring = false;
    if (stream != nullptr) {
      arv_stream_set_emit_signals(stream, FALSE);
      g_object_unref(stream);  // joins the stream thread; our slots outlive it
      stream = nullptr;
    }
    if (camera != nullptr) {
      ArvDevice* dev = arv_camera_get_device(camera);
      if (control_lost_handler != 0 && dev != nullptr) g_signal_handler_disconnect(dev, control_lost_handler);
      control_lost_handler = 0;
      g_object_unref(camera);
      camera = nullptr;
    }
  }
  ~Device() { close(true); }
};

struct AravisCamera::Opened {
  std::unique_ptr<Device> device;
  Settings settings;
};

}  // namespace linenav::camera
