// SPDX-License-Identifier: MIT
// Online map building; see map_builder.hpp.
#include "linenav/pipeline/map/map_builder.hpp"

#include <cmath>

namespace linenav::map {

MapBuilderOptions MapBuilderOptions::fromConfig(const core::DaemonConfig& c) {
  MapBuilderOptions o;
  o.selector.min_three_view_matches = c.navigation.min_three_view_matches;
  o.selector.min_inlier_ratio = c.navigation.min_inlier_ratio;
  o.selector.min_three_view_fraction = c.navigation.min_three_view_fraction;
  o.selector.min_motion_px = c.navigation.min_motion_px;
  o.selector.rematch_key_lines = c.navigation.rematch_key_lines;
  o.selector.ransac.threshold_px = c.navigation.trifocal_threshold_px;
  o.selector.match = matching::Match2Options::fromConfig(c.matching);
  o.extractor = features::ExtractorOptions::fromConfig(c.features);
  return o;
}

namespace {

MapParams paramsOf(const MapBuilderOptions& o) {
  MapParams p;
  p.min_three_view_matches = o.selector.min_three_view_matches;
  p.min_inlier_ratio = o.selector.min_inlier_ratio;
  p.descriptor = o.extractor.descriptor;
  p.min_length_px = o.extractor.min_length_px;
  p.describe_smoothing_px = o.extractor.describe_smoothing;
  p.source = o.source;
  return p;
}

// The RANSAC threshold is in pixels of this camera (matching::RansacOptions).
SelectorParams selectorFor(SelectorParams s, const core::Intrinsics& K) {
  s.ransac.focal_px = K.fx;
  return s;
}

}  // namespace

MapBuilder::MapBuilder(const core::Intrinsics& K, MapBuilderOptions options)
    : options_(std::move(options)),
      extractor_(K, options_.extractor),
      selector_(selectorFor(options_.selector, K)),
      map_(K, paramsOf(options_)) {}

std::optional<int> MapBuilder::addFrame(const cv::Mat& gray, double time_s, std::optional<core::Pose2> pose) {
  if (!pose) arc_known_ = false;
  if (arc_known_) {
    const double step = last_pose_ ? std::hypot(pose->x - last_pose_->x, pose->y - last_pose_->y) : 0.0;
    arc_.push_back((arc_.empty() ? 0.0 : arc_.back()) + step);
    last_pose_ = pose;
  }
  MapFrame f;
  f.index = frames_++;
  f.time_s = time_s;
  f.pose = pose;
  extractor_.extract(gray, f.features);
  // Every frame may become I_c-1 and thus a key image, so its pixels are kept until then.
  if (options_.keep_images) f.image = gray.clone();
  std::optional<SelectedKey> key = selector_.feed(std::move(f));
  if (!key) return std::nullopt;
  store(std::move(*key));
  return static_cast<int>(map_.size()) - 1;
}

void MapBuilder::store(SelectedKey key) {
  KeyImage k;
  k.frame = key.frame.index;
  k.time_s = key.frame.time_s;
  k.pose = key.frame.pose;
  if (arc_known_ && key.frame.index >= 0 && static_cast<std::size_t>(key.frame.index) < arc_.size()) {
    k.arc_m = arc_[static_cast<std::size_t>(key.frame.index)];
  }
  k.features = std::move(key.frame.features);
  k.image = std::move(key.frame.image);
  map_.appendKeyImage(std::move(k));
}

Map MapBuilder::finish() {
  if (std::optional<SelectedKey> last = selector_.finish()) store(std::move(*last));
  if (!arc_known_) {
    // A frame came without a pose: no key image's distance is known (all or none).
    for (std::size_t i = 0; i < map_.size(); ++i) map_.key(static_cast<int>(i)).arc_m.reset();
  }
  Map out = std::move(map_);
  map_ = Map(out.intrinsics(), out.params());
  return out;
}

}  // namespace linenav::map
