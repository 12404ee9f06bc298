// AravisCamera: connection set-up, the grab path, clock mapping, loss and reconnection.
#include "linenav/drivers/camera/aravis_camera.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <netdb.h>
#include <netinet/in.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "linenav/drivers/camera/device_options.hpp"

namespace linenav::camera {

namespace {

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

std::string prefix(const AravisConfig& c) {
  return "camera aravis:" + c.address + ": ";
}

void throwIf(Gerr& e, const AravisConfig& c, const std::string& step) {
  if (e.failed()) throw CameraError(prefix(c) + step + ": " + e.message());
}

// One ArvBuffer of the pool: the stream thread notes when it finished the frame.
struct BufferSlot {
  std::atomic<std::uint64_t> frame_id{0};
  std::atomic<std::int64_t> done_ns{0};
};

void onStreamEvent(void* /*user_data*/, ArvStreamCallbackType type, ArvBuffer* buffer) {
  if (type != ARV_STREAM_CALLBACK_TYPE_BUFFER_DONE || buffer == nullptr) return;
  auto* slot = static_cast<BufferSlot*>(const_cast<void*>(arv_buffer_get_user_data(buffer)));
  if (slot == nullptr) return;
  slot->done_ns.store(core::toNs(core::now()), std::memory_order_relaxed);
  slot->frame_id.store(arv_buffer_get_frame_id(buffer), std::memory_order_release);
}

// GenICam 8-bit Bayer names -> OpenCV conversion codes. OpenCV names a pattern by the
// second row's colours, so GenICam's RG is OpenCV's BG and so on.
int bayerToGrayCode(ArvPixelFormat f) {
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

int roundDownTo(int v, int lo, int inc) {
  if (inc <= 1) return v;
  return lo + ((v - lo) / inc) * inc;
}

std::string knownDevices() {
  arv_update_device_list();
  const unsigned n = arv_get_n_devices();
  if (n == 0) return "no GenICam camera was discovered";
  std::string s = "discovered: ";
  for (unsigned i = 0; i < n; ++i) {
    if (i > 0) s += ", ";
    const char* id = arv_get_device_id(i);
    const char* addr = arv_get_device_address(i);
    s += std::string(id != nullptr ? id : "?") + " (" + (addr != nullptr ? addr : "?") + ")";
  }
  return s;
}

bool isIpv4(const std::string& s) {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

// A device ID (or serial number) of a GigE Vision camera is resolved to its IP address
// through discovery and the camera is opened by that address: opening by the discovered
// name can bind the stream to the wrong local interface and receive nothing. Returns
// nothing when discovery does not list it and it is not a resolvable host name.
std::optional<std::string> openableName(const std::string& address) {
  if (isIpv4(address)) return address;
  arv_update_device_list();
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    const char* id = arv_get_device_id(i);
    const char* serial = arv_get_device_serial_nbr(i);
    const char* protocol = arv_get_device_protocol(i);
    const char* ip = arv_get_device_address(i);
    const bool match = (id != nullptr && address == id) || (serial != nullptr && address == serial);
    if (!match) continue;
    if (protocol != nullptr && std::string(protocol) == "GigEVision" && ip != nullptr && isIpv4(ip)) return ip;
    return id != nullptr ? id : address;
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (getaddrinfo(address.c_str(), nullptr, &hints, &found) == 0) {
    freeaddrinfo(found);
    return address;  // a host name: Aravis resolves it and talks to it by address
  }
  return std::nullopt;
}

}  // namespace

struct AravisCamera::Device {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  std::vector<BufferSlot> slots;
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

struct AravisCamera::Opened {
  std::unique_ptr<Device> device;
  Settings settings;
};

AravisConfig parseAravisUri(const std::string& uri, const OpenOptions& options) {
  const CameraUri parsed = parseCameraUri(uri);
  if (parsed.scheme != "aravis") throw CameraError("camera address '" + uri + "': not an aravis: address");
  DeviceOptions o(uri, parsed.target);
  AravisConfig c;
  c.address = o.target();
  if (c.address.empty()) {
    throw CameraError("camera address '" + uri + "': expected aravis:ID-OR-IP (a device ID or an IP address)");
  }
  c.width = options.width;
  c.height = options.height;
  c.fps = options.fps;
  c.calibration = options.calibration;
  if (auto v = o.integer("width", 1, 65535)) c.width = static_cast<int>(*v);
  if (auto v = o.integer("height", 1, 65535)) c.height = static_cast<int>(*v);
  if (auto v = o.integer("offset_x", 0, 65535)) c.offset_x = static_cast<int>(*v);
  if (auto v = o.integer("offset_y", 0, 65535)) c.offset_y = static_cast<int>(*v);
  if (auto v = o.number("fps", 0.1, 10000.0)) c.fps = *v;
  if (auto v = o.string("exposure_us")) {
    if (*v != "auto") c.exposure_us = o.number("exposure_us", 1.0, 1e8);
  }
  if (auto v = o.string("gain_db")) {
    if (*v != "auto") c.gain_db = o.number("gain_db", -100.0, 100.0);
  }
  if (auto v = o.integer("packet_size", 0, 65535)) c.packet_size = static_cast<int>(*v);
  if (auto v = o.integer("socket_buffer", 65536, 1 << 30)) c.socket_buffer_bytes = static_cast<int>(*v);
  if (auto v = o.integer("buffers", 2, 256)) c.buffers = static_cast<int>(*v);
  if (auto v = o.number("lost_after_s", 0.01, 60.0)) c.lost_after = core::fromSeconds(*v);
  if (auto v = o.boolean("undistort")) c.undistort = *v;
  if (auto v = o.string("calibration")) c.calibration = *v;
  o.finish();
  if (c.fps <= 0.0 || !std::isfinite(c.fps)) o.fail("fps", std::to_string(c.fps), "must be > 0");
  if (core::toSeconds(c.lost_after) < 2.0 / c.fps) {
    o.fail("lost_after_s", std::to_string(core::toSeconds(c.lost_after)),
           "must cover at least two frame periods (" + std::to_string(2.0 / c.fps) + " s at " + std::to_string(c.fps) +
               " fps)");
  }
  if (c.undistort && c.calibration.empty()) o.fail("undistort", "true", "needs a calibration file");
  return c;
}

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

AravisCamera::Opened AravisCamera::openDevice() const {
  Gerr e;
  auto dev = std::make_unique<Device>(static_cast<std::size_t>(config_.buffers));
  const std::optional<std::string> name = openableName(config_.address);
  if (!name) {
    throw CameraError(prefix(config_) + "no camera with ID, serial number or address '" + config_.address + "'; " +
                      knownDevices());
  }
  dev->camera = arv_camera_new(name->c_str(), e.out());
  if (dev->camera == nullptr || e.failed()) {
    const std::string why = e.failed() ? e.message() : "not found";
    throw CameraError(prefix(config_) + "cannot open camera with ID or address '" + config_.address + "' (" + why +
                      "); " + knownDevices());
  }
  ArvCamera* cam = dev->camera;
  Settings s;
  auto str = [](const char* p) { return std::string(p != nullptr ? p : ""); };
  s.vendor = str(arv_camera_get_vendor_name(cam, nullptr));
  s.model = str(arv_camera_get_model_name(cam, nullptr));
  s.serial = str(arv_camera_get_device_serial_number(cam, nullptr));
  s.device_id = str(arv_camera_get_device_id(cam, nullptr));
  s.gige = arv_camera_is_gv_device(cam);

  // Stop anything a previous owner left running before changing the format.
  arv_camera_stop_acquisition(cam, nullptr);

  // Pixel format: Mono8, else an 8-bit Bayer pattern converted to gray.
  {
    guint n = 0;
    const char** formats = arv_camera_dup_available_pixel_formats_as_strings(cam, &n, e.out());
    std::vector<std::string> names;
    for (guint i = 0; formats != nullptr && i < n; ++i) names.emplace_back(formats[i] != nullptr ? formats[i] : "");
    g_free(formats);
    e.clear();
    const char* wanted[] = {"Mono8", "BayerRG8", "BayerGR8", "BayerGB8", "BayerBG8"};
    std::string chosen;
    for (const char* w : wanted) {
      if (names.empty() || std::find(names.begin(), names.end(), w) != names.end()) {
        chosen = w;
        break;
      }
    }
    if (chosen.empty()) {
      std::string all;
      for (const auto& n2 : names) all += (all.empty() ? "" : ", ") + n2;
      throw CameraError(prefix(config_) + "no Mono8 or 8-bit Bayer pixel format (camera offers: " + all + ")");
    }
    arv_camera_set_pixel_format_from_string(cam, chosen.c_str(), e.out());
    throwIf(e, config_, "set PixelFormat " + chosen);
    dev->pixel_format = arv_camera_get_pixel_format(cam, e.out());
    throwIf(e, config_, "read PixelFormat");
    s.pixel_format = str(arv_camera_get_pixel_format_as_string(cam, nullptr));
    if (dev->pixel_format != ARV_PIXEL_FORMAT_MONO_8 && bayerToGrayCode(dev->pixel_format) < 0) {
      throw CameraError(prefix(config_) + "camera kept pixel format " + s.pixel_format + " (not Mono8 or Bayer 8)");
    }
  }

  // Region of interest, clamped to the sensor and the width/height increments.
  {
    int sensor_w = 0, sensor_h = 0;
    arv_camera_get_sensor_size(cam, &sensor_w, &sensor_h, e.out());
    throwIf(e, config_, "read sensor size");
    int wmin = 1, wmax = sensor_w, hmin = 1, hmax = sensor_h;
    arv_camera_get_width_bounds(cam, &wmin, &wmax, nullptr);
    arv_camera_get_height_bounds(cam, &hmin, &hmax, nullptr);
    const int winc = std::max(1, arv_camera_get_width_increment(cam, nullptr));
    const int hinc = std::max(1, arv_camera_get_height_increment(cam, nullptr));
    const int w = roundDownTo(std::clamp(config_.width, wmin, std::min(wmax, sensor_w)), wmin, winc);
    const int h = roundDownTo(std::clamp(config_.height, hmin, std::min(hmax, sensor_h)), hmin, hinc);
    int x = config_.offset_x.value_or((sensor_w - w) / 2);
    int y = config_.offset_y.value_or((sensor_h - h) / 2);
    x = std::clamp(x, 0, sensor_w - w);
    y = std::clamp(y, 0, sensor_h - h);
    if (arv_camera_is_region_offset_available(cam, nullptr)) {
      const int xinc = std::max(1, arv_camera_get_x_offset_increment(cam, nullptr));
      const int yinc = std::max(1, arv_camera_get_y_offset_increment(cam, nullptr));
      x = roundDownTo(x, 0, xinc);
      y = roundDownTo(y, 0, yinc);
    } else {
      x = 0;
      y = 0;
    }
    arv_camera_set_region(cam, x, y, w, h, e.out());
    throwIf(e, config_, "set region " + std::to_string(w) + "x" + std::to_string(h));
    arv_camera_get_region(cam, &s.x, &s.y, &s.width, &s.height, e.out());
    throwIf(e, config_, "read region");
  }

  // Free-running at the requested rate.
  arv_camera_set_acquisition_mode(cam, ARV_ACQUISITION_MODE_CONTINUOUS, e.out());
  throwIf(e, config_, "set AcquisitionMode Continuous");
  arv_camera_clear_triggers(cam, nullptr);
  if (arv_camera_is_frame_rate_available(cam, nullptr)) {
    double lo = 0.0, hi = 0.0;
    arv_camera_get_frame_rate_bounds(cam, &lo, &hi, nullptr);
    const double fps = (hi > lo) ? std::clamp(config_.fps, lo, hi) : config_.fps;
    arv_camera_set_frame_rate(cam, fps, e.out());
    throwIf(e, config_, "set frame rate " + std::to_string(fps));
    s.fps = arv_camera_get_frame_rate(cam, nullptr);
  } else {
    s.fps = config_.fps;
  }

  // Exposure and gain: fixed when given, else the camera's continuous auto mode.
  if (arv_camera_is_exposure_time_available(cam, nullptr)) {
    if (config_.exposure_us) {
      if (arv_camera_is_exposure_auto_available(cam, nullptr))
        arv_camera_set_exposure_time_auto(cam, ARV_AUTO_OFF, nullptr);
      double lo = 0.0, hi = 0.0;
      arv_camera_get_exposure_time_bounds(cam, &lo, &hi, nullptr);
      const double v = (hi > lo) ? std::clamp(*config_.exposure_us, lo, hi) : *config_.exposure_us;
      arv_camera_set_exposure_time(cam, v, e.out());
      throwIf(e, config_, "set exposure " + std::to_string(v) + " us");
    } else if (arv_camera_is_exposure_auto_available(cam, nullptr)) {
      arv_camera_set_exposure_time_auto(cam, ARV_AUTO_CONTINUOUS, e.out());
      throwIf(e, config_, "set ExposureAuto Continuous");
      s.exposure_auto = true;
    }
    s.exposure_us = arv_camera_get_exposure_time(cam, nullptr);
  } else if (config_.exposure_us) {
    throw CameraError(prefix(config_) + "exposure_us given but the camera has no ExposureTime feature");
  }
  if (arv_camera_is_gain_available(cam, nullptr)) {
    if (config_.gain_db) {
      if (arv_camera_is_gain_auto_available(cam, nullptr)) arv_camera_set_gain_auto(cam, ARV_AUTO_OFF, nullptr);
      double lo = 0.0, hi = 0.0;
      arv_camera_get_gain_bounds(cam, &lo, &hi, nullptr);
      const double v = (hi > lo) ? std::clamp(*config_.gain_db, lo, hi) : *config_.gain_db;
      arv_camera_set_gain(cam, v, e.out());
      throwIf(e, config_, "set gain " + std::to_string(v));
    } else if (arv_camera_is_gain_auto_available(cam, nullptr)) {
      arv_camera_set_gain_auto(cam, ARV_AUTO_CONTINUOUS, e.out());
      throwIf(e, config_, "set GainAuto Continuous");
      s.gain_auto = true;
    }
    s.gain_db = arv_camera_get_gain(cam, nullptr);
  } else if (config_.gain_db) {
    throw CameraError(prefix(config_) + "gain_db given but the camera has no Gain feature");
  }

  // GigE transport: packet size, then a fixed large socket buffer on the stream.
  if (s.gige) {
    if (config_.packet_size > 0) {
      arv_camera_gv_set_packet_size(cam, config_.packet_size, e.out());
      throwIf(e, config_, "set packet size " + std::to_string(config_.packet_size));
    } else {
      (void)arv_camera_gv_auto_packet_size(cam, e.out());
      e.clear();  // negotiation is best effort; the device's current size still works
    }
    s.packet_size = static_cast<int>(arv_camera_gv_get_packet_size(cam, nullptr));
  }

  dev->stream = arv_camera_create_stream(cam, onStreamEvent, nullptr, e.out());
  if (dev->stream == nullptr || e.failed()) {
    throw CameraError(prefix(config_) + "cannot create stream: " + (e.failed() ? e.message() : "unknown reason"));
  }
  if (s.gige) {
    g_object_set(dev->stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                 config_.socket_buffer_bytes, "packet-resend", ARV_GV_STREAM_PACKET_RESEND_ALWAYS, nullptr);
    s.socket_buffer_bytes = config_.socket_buffer_bytes;
  }
  const guint payload = arv_camera_get_payload(cam, e.out());
  throwIf(e, config_, "read payload size");
  for (auto& slot : dev->slots) {
    arv_stream_push_buffer(dev->stream, arv_buffer_new_full(payload, nullptr, &slot, nullptr));
  }

  ArvDevice* adev = arv_camera_get_device(cam);
  dev->control_lost_handler = g_signal_connect(adev, "control-lost", G_CALLBACK(&Device::onControlLost), dev.get());

  arv_camera_start_acquisition(cam, e.out());
  throwIf(e, config_, "start acquisition");
  dev->acquiring = true;

  return Opened{std::move(dev), s};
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
    auto* slot = static_cast<BufferSlot*>(const_cast<void*>(arv_buffer_get_user_data(buffer)));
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
    } else if (const int code = bayerToGrayCode(fmt); code >= 0) {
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
