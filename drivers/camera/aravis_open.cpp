// SPDX-License-Identifier: MIT
// AravisCamera's connection set-up: finding the device, configuring it (pixel format,
// region, rate, exposure, gain, GigE transport) and starting its stream; see
// aravis_device.hpp for how the work is split.
#include <arpa/inet.h>
#include <arv.h>
#include <netdb.h>
#include <netinet/in.h>

#include <algorithm>
#include <cmath>

#include "linenav/drivers/camera/aravis_camera.hpp"
#include "linenav/drivers/camera/aravis_device.hpp"
#include "linenav/drivers/camera/device_options.hpp"

namespace linenav::camera {

namespace aravis {

void onStreamEvent(void* /*user_data*/, ArvStreamCallbackType type, ArvBuffer* buffer) {
  if (type != ARV_STREAM_CALLBACK_TYPE_BUFFER_DONE || buffer == nullptr) return;
  auto* slot = static_cast<BufferSlot*>(const_cast<void*>(arv_buffer_get_user_data(buffer)));
  if (slot == nullptr) return;
  slot->done_ns.store(core::toNs(core::now()), std::memory_order_relaxed);
  slot->frame_id.store(arv_buffer_get_frame_id(buffer), std::memory_order_release);
}

}  // namespace aravis

namespace {

using aravis::Gerr;
using aravis::prefix;
using aravis::throwIf;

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
    if (dev->pixel_format != ARV_PIXEL_FORMAT_MONO_8 && aravis::bayerToGrayCode(dev->pixel_format) < 0) {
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

  dev->stream = arv_camera_create_stream(cam, aravis::onStreamEvent, nullptr, e.out());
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

}  // namespace linenav::camera
