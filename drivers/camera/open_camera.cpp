// SPDX-License-Identifier: MIT
// Camera address parsing and dispatch to the real driver for each scheme.
#include "linenav/drivers/camera/aravis_camera.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/camera/replay_camera.hpp"
#include "linenav/drivers/camera/v4l2_camera.hpp"

namespace linenav::camera {

CameraUri parseCameraUri(const std::string& uri) {
  const auto colon = uri.find(':');
  if (colon == std::string::npos || colon == 0) {
    throw CameraError("camera address '" + uri +
                      "': expected scheme:target (aravis:ID-OR-IP, v4l2:/dev/videoN, replay:DIR, sim:WORLD)");
  }
  return CameraUri{uri.substr(0, colon), uri.substr(colon + 1)};
}

std::unique_ptr<Camera> openCamera(const std::string& uri, const OpenOptions& options) {
  const CameraUri parsed = parseCameraUri(uri);
  // Each real driver adds its scheme here; stand-ins (sim:) are added by drivers/devices.
  if (parsed.scheme == "aravis") return std::make_unique<AravisCamera>(parseAravisUri(uri, options));
  if (parsed.scheme == "v4l2") return std::make_unique<V4l2Camera>(parseV4l2Uri(uri, options));
  if (parsed.scheme == "replay") {
    try {
      return std::make_unique<ReplayCamera>(parsed.target);
    } catch (const RecordingError& e) {
      throw CameraError("camera address '" + uri + "': " + e.what());
    }
  }
  throw CameraError("camera address '" + uri + "': unknown scheme '" + parsed.scheme +
                    "' (known: aravis, v4l2, replay)");
}

}  // namespace linenav::camera
