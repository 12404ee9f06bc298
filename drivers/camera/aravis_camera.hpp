// SPDX-License-Identifier: MIT
// GenICam cameras (GigE Vision, USB3 Vision) through Aravis 0.8, behind the Camera face.
//
// What it guarantees:
// - Frames come out as 8-bit gray: Mono8 is copied, 8-bit Bayer is converted, both straight
//   into the caller's buffer (no reallocation when it already has the right size).
// - capture_time is the camera's own timestamp mapped onto the steady clock (offset tracked
//   as the smallest receive-minus-camera delay seen, allowed to creep up by a bounded drift
//   rate so it follows clock skew); receive_time is the steady time at which Aravis finished
//   assembling the frame. capture_time <= receive_time always.
// - A stream that delivers no complete frame for `lost_after` is reported Lost at once (the
//   robot must stop). A background thread then tears the dead connection down and keeps
//   reopening the camera by its address every `reconnect_interval` (each attempt on a
//   vanished GigE device blocks for Aravis's GVCP retries, ~2.5 s, which is why it is not
//   done in grab()); grab() keeps returning Lost within its timeout until the camera is
//   back, then frames again. `reconnects` counts the successes.
// - One thread uses the camera: grab(), counters() and describe() are not synchronised.
// - Counters: completed / failed buffers and pool underruns as Aravis counts them, plus our
//   grab timeouts.
// Buffers: a pool of `buffers` payload-sized ArvBuffers allocated at start; each is pushed
// back to the stream as soon as its pixels are copied out.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "linenav/drivers/camera/calibration.hpp"
#include "linenav/drivers/camera/camera.hpp"

namespace linenav::camera {

struct AravisConfig {
  std::string address;  // Aravis device ID ("Vendor-Model-Serial"), IP address or host name
  int width = 640;      // region of interest; clamped to the sensor and its increments
  int height = 480;
  std::optional<int> offset_x;  // empty = centred on the sensor
  std::optional<int> offset_y;
  double fps = 30.0;
  std::optional<double> exposure_us;   // empty = ExposureAuto=Continuous when the camera has it
  std::optional<double> gain_db;       // empty = GainAuto=Continuous when the camera has it
  int packet_size = 0;                 // GigE packet size in bytes; 0 = negotiate the largest that passes
  int socket_buffer_bytes = 16 << 20;  // fixed kernel receive buffer for the GVSP socket
  int buffers = 8;                     // ArvBuffers in the stream pool
  core::Duration lost_after = std::chrono::milliseconds(500);
  core::Duration reconnect_interval = std::chrono::milliseconds(500);
  std::string calibration;  // calibration file; empty = intrinsics unknown (invalid)
  bool undistort = false;   // remap frames with the calibration
};

// Builds the config from `aravis:ADDRESS[?key=value&...]` and the generic open options.
// Keys: width height offset_x offset_y fps exposure_us gain_db packet_size socket_buffer
// buffers lost_after_s undistort calibration.
[[nodiscard]] AravisConfig parseAravisUri(const std::string& uri, const OpenOptions& options = {});

struct AravisCounters : CameraCounters {
  std::uint64_t reconnects = 0;
  std::uint64_t losses = 0;
};

class AravisCamera final : public Camera {
 public:
  // Opens and starts streaming; throws CameraError naming the address and the cause
  // (unknown ID, unreachable address, unsupported pixel format, ...).
  explicit AravisCamera(AravisConfig config);
  ~AravisCamera() override;

  [[nodiscard]] GrabResult grab(cv::Mat& out, core::Duration timeout) override;
  [[nodiscard]] const core::Intrinsics& intrinsics() const override { return intrinsics_; }
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] CameraCounters counters() const override { return aravisCounters(); }
  [[nodiscard]] AravisCounters aravisCounters() const;

  // What was actually negotiated with the device.
  struct Settings {
    std::string vendor, model, serial, device_id, pixel_format;
    int x = 0, y = 0, width = 0, height = 0;
    double fps = 0.0;
    double exposure_us = 0.0;
    double gain_db = 0.0;
    bool exposure_auto = false;
    bool gain_auto = false;
    int packet_size = 0;          // 0 when not a GigE device
    int socket_buffer_bytes = 0;  // requested fixed size
    bool gige = false;
  };
  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }

  struct Device;  // the Aravis objects of one connection (aravis_camera.cpp)

 private:
  struct Opened;
  struct Reaper;
  [[nodiscard]] Opened openDevice() const;  // reads only config_: safe on the reconnect thread
  void adopt(Opened&& opened);
  void accumulateCounters() noexcept;
  void startReconnecting();
  [[nodiscard]] bool streamIsLost(core::Timestamp now) const;

  AravisConfig config_;
  Settings settings_;
  core::Intrinsics intrinsics_;
  std::optional<Undistorter> undistorter_;
  cv::Mat raw_;  // gray frame before undistortion, kept across frames

  std::unique_ptr<Device> device_;
  bool lost_ = false;
  std::string lost_reason_;
  core::Timestamp last_frame_{};
  // Reconnection (off the frame path): the worker leaves its result here.
  std::mutex reconnect_mutex_;
  std::condition_variable reconnect_cv_;
  std::unique_ptr<Opened> reconnected_;  // guarded by reconnect_mutex_
  std::string reconnect_error_;          // guarded by reconnect_mutex_
  std::jthread reconnector_;
  std::unique_ptr<Reaper> reaper_;
  // Camera-to-steady offset (ns) and when it was last updated.
  std::optional<std::int64_t> clock_offset_ns_;
  core::Timestamp clock_offset_at_{};

  AravisCounters base_counters_;  // counts of earlier connections
  std::uint64_t timeouts_ = 0;
};

}  // namespace linenav::camera
