// SPDX-License-Identifier: MIT
// AravisCamera running a connection: the grab path, clock mapping, loss and reconnection
// (the set-up is aravis_open.cpp; see aravis_device.hpp).
#include "linenav/drivers/camera/aravis_camera.hpp"

#include <arv.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <thread>

#include "linenav/drivers/camera/aravis_device.hpp"

namespace linenav::camera {

namespace {

using aravis::prefix;

}  // namespace

// Destroys dead connections on its own thread, in order.
struct AravisCamera::Reaper {
  std::mutex mutex;
  std::condition_variable_any wake;
  std::vector<std::unique_ptr<Device>> queue;
  std::jthread thread{[this](std::stop_token stop) {
    for (;;) {
      std::vector<std::unique_ptr<Device>> batch;
      {
        std::unique_lock lock(mutex);
        wake.wait(lock, stop, [this] { return !queue.empty(); });
        batch.swap(queue);
      }
      if (batch.empty() && stop.stop_requested()) return;
      for (auto& d : batch) {
        d->close(false);  // no stop command: the device is not answering
        d.reset();
      }
    }
  }};

  void bury(std::unique_ptr<Device> device) {
    {
      std::lock_guard lock(mutex);
      queue.push_back(std::move(device));
    }
    wake.notify_one();
  }
  ~Reaper() {
    thread.request_stop();
    thread.join();  // finishes what is queued
  }
};

AravisCamera::AravisCamera(AravisConfig config) : config_(std::move(config)) {
  if (!config_.calibration.empty()) {
    try {
      intrinsics_ = loadIntrinsics(config_.calibration, cv::Size(config_.width, config_.height));
    } catch (const CalibrationError& e) {
      throw CameraError(prefix(config_) + e.what());
    }
  } else {
    intrinsics_ = core::Intrinsics{};
    intrinsics_.width = config_.width;
    intrinsics_.height = config_.height;
  }
  adopt(openDevice());
  if (!config_.calibration.empty()) {
    if (intrinsics_.width != settings_.width || intrinsics_.height != settings_.height) {
      const std::string what = prefix(config_) + config_.calibration + ": calibrated for " +
                               std::to_string(intrinsics_.width) + "x" + std::to_string(intrinsics_.height) +
                               " but the camera delivers " + std::to_string(settings_.width) + "x" +
                               std::to_string(settings_.height);
      throw CameraError(what);
    }
    if (config_.undistort) {
      undistorter_.emplace(intrinsics_);
      intrinsics_ = undistorter_->output();
    }
  } else {
    intrinsics_.width = settings_.width;
    intrinsics_.height = settings_.height;
  }
}

AravisCamera::~AravisCamera() {
  if (reconnector_.joinable()) {
    reconnector_.request_stop();
    reconnector_.join();
  }
  device_.reset();  // Device's destructor stops acquisition and releases the camera
  reaper_.reset();  // waits for any dead connection still being torn down
}

void AravisCamera::adopt(Opened&& opened) {
  settings_ = opened.settings;
  device_ = std::move(opened.device);
  lost_ = false;
  lost_reason_.clear();
  last_frame_ = core::now();
  clock_offset_ns_.reset();  // a reopened camera may have reset its clock
}

void AravisCamera::accumulateCounters() noexcept {
  if (!device_ || device_->stream == nullptr) return;
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(device_->stream, &completed, &failures, &underruns);
  base_counters_.completed += completed;
  base_counters_.failed += failures;
  base_counters_.underruns += underruns;
}

void AravisCamera::startReconnecting() {
  accumulateCounters();
  {
    std::lock_guard lock(reconnect_mutex_);
    reconnected_.reset();
    reconnect_error_.clear();
  }
  // Tearing the dead connection down can take seconds (Aravis waits through GVCP retries to
  // release control); it happens on the reaper's thread while reopening goes ahead.
  if (!reaper_) reaper_ = std::make_unique<Reaper>();
  reaper_->bury(std::move(device_));
  reconnector_ = std::jthread([this](std::stop_token stop) {
    std::condition_variable_any pause;
    std::mutex pause_mutex;
    while (!stop.stop_requested()) {
      try {
        auto opened = std::make_unique<Opened>(openDevice());
        std::lock_guard lock(reconnect_mutex_);
        reconnected_ = std::move(opened);
        reconnect_cv_.notify_all();
        return;
      } catch (const CameraError& e) {
        std::lock_guard lock(reconnect_mutex_);
        reconnect_error_ = e.what();
      }
      std::unique_lock lock(pause_mutex);
      pause.wait_for(lock, stop, config_.reconnect_interval, [] { return false; });
    }
  });
}

AravisCounters AravisCamera::aravisCounters() const {
  AravisCounters c = base_counters_;
  if (device_ && device_->stream != nullptr) {
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(device_->stream, &completed, &failures, &underruns);
    c.completed += completed;
    c.failed += failures;
    c.underruns += underruns;
  }
  c.timeouts = timeouts_;
  return c;
}

bool AravisCamera::streamIsLost(core::Timestamp t) const {
  return device_->control_lost.load(std::memory_order_acquire) || t - last_frame_ > config_.lost_after;
}

GrabResult AravisCamera::grab(cv::Mat& out, core::Duration timeout) {
  GrabResult r;
  const core::Timestamp deadline = core::now() + timeout;

  if (lost_) {
    // The reconnect thread works; wait for it at most until the deadline.
    std::unique_ptr<Opened> opened;
    std::string why;
    {
      std::unique_lock lock(reconnect_mutex_);
      reconnect_cv_.wait_until(lock, deadline, [this] { return reconnected_ != nullptr; });
      opened = std::move(reconnected_);
      why = reconnect_error_;
    }
    if (!opened) {
      r.status = GrabResult::Status::Lost;
      r.error = why.empty() ? lost_reason_ : lost_reason_ + "; reconnecting: " + why;
      return r;
    }
    reconnector_.join();  // it returned after handing over
    adopt(std::move(*opened));
    ++base_counters_.reconnects;
  }

  for (;;) {
    const core::Timestamp t = core::now();
    if (streamIsLost(t)) {
      lost_ = true;
      ++base_counters_.losses;
      lost_reason_ =
          prefix(config_) + (device_->control_lost.load()
                                 ? "control channel lost"
                                 : "no frame for " + std::to_string(core::toSeconds(t - last_frame_)) + " s");
      r.status = GrabResult::Status::Lost;
      r.error = lost_reason_;
      startReconnecting();
      return r;
    }
    if (t >= deadline) {
      ++timeouts_;
      r.status = GrabResult::Status::Timeout;
      return r;
    }
    const core::Timestamp wake = std::min(deadline, last_frame_ + config_.lost_after + std::chrono::milliseconds(1));
    const auto wait_us =
        std::max<std::int64_t>(1000, std::chrono::duration_cast<std::chrono::microseconds>(wake - t).count());
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(device_->stream, static_cast<guint64>(wait_us));
    if (buffer == nullptr) continue;
    if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS ||
        arv_buffer_get_payload_type(buffer) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE) {
      arv_stream_push_buffer(device_->stream, buffer);  // counted by Aravis as a failure
      continue;
    }

    const core::Timestamp popped = core::now();
    auto* slot = static_cast<aravis::BufferSlot*>(const_cast<void*>(arv_buffer_get_user_data(buffer)));
    const std::uint64_t frame_id = arv_buffer_get_frame_id(buffer);
    // The done callback runs just after the buffer is queued, so a very quick pop can
    // beat it; then the pop time is the completion time to within microseconds.
    core::Timestamp received = popped;
    if (slot != nullptr && slot->frame_id.load(std::memory_order_acquire) == frame_id) {
      received = std::min(popped, core::fromNs(slot->done_ns.load(std::memory_order_relaxed)));
    }

    const int w = arv_buffer_get_image_width(buffer);
    const int h = arv_buffer_get_image_height(buffer);
    gint pad_x = 0, pad_y = 0;
    arv_buffer_get_image_padding(buffer, &pad_x, &pad_y);
    std::size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer, &size);
    const std::size_t stride = static_cast<std::size_t>(w) + static_cast<std::size_t>(std::max(0, pad_x));
    if (data == nullptr || w <= 0 || h <= 0 ||
        size < stride * static_cast<std::size_t>(h - 1) + static_cast<std::size_t>(w)) {
      arv_stream_push_buffer(device_->stream, buffer);
      ++base_counters_.failed;
      continue;
    }
    const cv::Mat src(h, w, CV_8UC1, const_cast<void*>(data), stride);
    cv::Mat& dst = undistorter_ ? raw_ : out;
    if (dst.rows != h || dst.cols != w || dst.type() != CV_8UC1) dst.create(h, w, CV_8UC1);
    const ArvPixelFormat fmt = arv_buffer_get_image_pixel_format(buffer);
    if (fmt == ARV_PIXEL_FORMAT_MONO_8) {
      src.copyTo(dst);
    } else if (const int code = aravis::bayerToGrayCode(fmt); code >= 0) {
      cv::cvtColor(src, dst, code);
    } else {
      arv_stream_push_buffer(device_->stream, buffer);
      ++base_counters_.failed;
      continue;
    }
    const std::uint64_t camera_ns = arv_buffer_get_timestamp(buffer);
    arv_stream_push_buffer(device_->stream, buffer);
    if (undistorter_) undistorter_->apply(raw_, out);

    // Camera clock -> steady clock: the offset is the smallest observed (receive - camera
    // time), i.e. the least-delayed frame, allowed to grow by at most 500 ppm of elapsed
    // time so it follows a camera clock that runs slow.
    core::Timestamp captured = received;
    if (camera_ns != 0) {
      const std::int64_t sample = core::toNs(received) - static_cast<std::int64_t>(camera_ns);
      if (!clock_offset_ns_) {
        clock_offset_ns_ = sample;
      } else {
        const std::int64_t elapsed = core::toNs(received) - core::toNs(clock_offset_at_);
        const std::int64_t allowed = *clock_offset_ns_ + std::max<std::int64_t>(0, elapsed / 2000);
        clock_offset_ns_ = std::min(allowed, sample);
      }
      clock_offset_at_ = received;
      captured = std::min(received, core::fromNs(static_cast<std::int64_t>(camera_ns) + *clock_offset_ns_));
    }

    last_frame_ = popped;
    r.status = GrabResult::Status::Ok;
    r.capture_time = captured;
    r.receive_time = received;
    r.sequence = frame_id;
    return r;
  }
}

std::string AravisCamera::describe() const {
  std::ostringstream o;
  o << "aravis:" << config_.address << " " << settings_.vendor << " " << settings_.model << " serial "
    << settings_.serial << " (" << settings_.device_id << "), " << settings_.pixel_format << " " << settings_.width
    << "x" << settings_.height << "+" << settings_.x << "+" << settings_.y << " at " << settings_.fps
    << " fps, exposure "
    << (settings_.exposure_auto ? "auto" : std::to_string(std::lround(settings_.exposure_us)) + " us") << ", gain "
    << (settings_.gain_auto ? std::string("auto") : cv::format("%.1f", settings_.gain_db));
  if (settings_.gige) {
    o << ", GigE packet " << settings_.packet_size << " B, socket buffer " << settings_.socket_buffer_bytes << " B";
    // Linux silently caps SO_RCVBUF at net.core.rmem_max for unprivileged processes.
    long rmem_max = 0;
    if (std::FILE* f = std::fopen("/proc/sys/net/core/rmem_max", "r")) {
      if (std::fscanf(f, "%ld", &rmem_max) != 1) rmem_max = 0;
      std::fclose(f);
    }
    if (rmem_max > 0 && rmem_max < settings_.socket_buffer_bytes) {
      o << " requested, kernel caps it at net.core.rmem_max = " << rmem_max << " B";
    }
  }
  o << ", " << config_.buffers << " buffers";
  if (undistorter_) o << ", undistorted";
  return o.str();
}

}  // namespace linenav::camera
