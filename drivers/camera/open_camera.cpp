// Camera address parsing and dispatch to the driver for each scheme.
#include "linenav/drivers/camera/aravis_camera.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/v4l2_camera.hpp"

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/camera/replay_camera.hpp"
#include "linenav/drivers/camera/sim_camera.hpp"
#include "linenav/drivers/sim/world.hpp"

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
  // Each driver adds its scheme here.
  if (parsed.scheme == "aravis") return std::make_unique<AravisCamera>(parseAravisUri(uri, options));
  if (parsed.scheme == "v4l2") return std::make_unique<V4l2Camera>(parseV4l2Uri(uri, options));
  if (parsed.scheme == "replay") {
    try {
      return std::make_unique<ReplayCamera>(parsed.target);
    } catch (const RecordingError& e) {
      throw CameraError("camera address '" + uri + "': " + e.what());
    }
  }
  if (parsed.scheme == "sim") {
    // The robot pose comes from the process-wide channel the simulated Pioneer feeds.
    try {
      const sim::WorldDesc world = sim::loadWorld(sim::findWorld(parsed.target.empty() ? "corridor" : parsed.target));
      sim::SimCameraOptions o;
      o.fps = options.fps;
      o.intrinsics = sim::defaultIntrinsics();
      if (options.width != o.intrinsics.width || options.height != o.intrinsics.height) {
        // Same field of view at another resolution.
        const double s = static_cast<double>(options.width) / o.intrinsics.width;
        o.intrinsics.width = options.width;
        o.intrinsics.height = options.height;
        o.intrinsics.fx *= s;
        o.intrinsics.fy *= s;
        o.intrinsics.cx = (options.width - 1) / 2.0;
        o.intrinsics.cy = (options.height - 1) / 2.0;
      }
      const sim::Path path(world.path.waypoints);
      sim::PoseChannel& channel = sim::defaultPoseChannel();
      if (channel.latest().time_s == 0.0 && channel.latest().pose.x == 0.0 && channel.latest().pose.y == 0.0) {
        channel.publish({path.start(), {}, {}, 0.0});
      }
      return std::make_unique<sim::SimCamera>(world, channel, o);
    } catch (const core::ConfigError& e) {
      throw CameraError("camera address '" + uri + "': " + e.what());
    }
  }
  throw CameraError("camera address '" + uri + "': unknown scheme '" + parsed.scheme +
                    "' (known: aravis, v4l2, replay, sim)");
}

}  // namespace linenav::camera
