// Camera address parsing and dispatch to the driver for each scheme.
#include "linenav/drivers/camera/camera.hpp"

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
  (void)options;
  // Each driver adds its scheme here.
  throw CameraError("camera address '" + uri + "': unknown scheme '" + parsed.scheme +
                    "' (known: aravis, v4l2, replay, sim)");
}

}  // namespace linenav::camera
