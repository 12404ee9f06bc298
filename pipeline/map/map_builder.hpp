// SPDX-License-Identifier: MIT
// Builds a map from teach frames, online (frame by frame, e.g. behind the recorder or the
// simulated teach drive) or offline (a recording): line extraction, then key image
// selection (Sec. II-C), then the linear adjacency graph in teach order.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/key_image_selector.hpp"
#include "linenav/pipeline/map/map.hpp"

namespace linenav::map {

struct MapBuilderOptions {
  SelectorParams selector;
  features::ExtractorOptions extractor;
  bool keep_images = true;  // store key image pixels in the map (for `map show` and people)
  std::string source;       // recorded in map.yaml

  // Key image criteria (and the trifocal threshold, in pixels of the map's camera: the builder
  // converts it with the intrinsics' fx) from the navigation section, the extractor from the
  // features section and the matcher from the matching section; everything else default.
  [[nodiscard]] static MapBuilderOptions fromConfig(const core::DaemonConfig& c);
};

class MapBuilder {
 public:
  // Throws std::invalid_argument (from the extractor) for unusable intrinsics.
  MapBuilder(const core::Intrinsics& K, MapBuilderOptions options = {});

  // One teach frame: 8-bit gray, of the intrinsics' size, as the camera gives it (with
  // distortion in the intrinsics the extractor undistorts it, features/undistort.hpp).
  // Returns the id of the key image this frame caused (it may be the previous frame), if any. The image is copied
  // only when it may become a key image, so the caller may reuse its buffer.
  std::optional<int> addFrame(const cv::Mat& gray, double time_s, std::optional<core::Pose2> pose = std::nullopt);
  // Adds the last frame as a key image and returns the map; the builder is then empty.
  [[nodiscard]] Map finish();

  [[nodiscard]] int frames() const noexcept { return frames_; }
  [[nodiscard]] std::size_t keyImages() const noexcept { return map_.size(); }
  [[nodiscard]] const TrackStats& lastStats() const noexcept { return selector_.lastStats(); }
  [[nodiscard]] const Map& map() const noexcept { return map_; }

 private:
  void store(SelectedKey key);

  MapBuilderOptions options_;
  features::Extractor extractor_;
  KeyImageSelector selector_;
  Map map_;
  int frames_ = 0;
  // Distance driven up to each frame (KeyImage::arc_m), from the poses given with the frames;
  // empty once a frame came without one.
  std::vector<double> arc_;
  std::optional<core::Pose2> last_pose_;
  bool arc_known_ = true;
};

}  // namespace linenav::map
