// SPDX-License-Identifier: MIT
// Crafted features for Navigator tests: three key images of the same 24 segments, 12
// vertical and 12 horizontal, each with its own random descriptor; views of any range of
// them, the vertical ones shifted sideways.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"
#include "linenav/pipeline/map/map.hpp"

namespace linenav::test {

inline core::Intrinsics intrinsics() {
  core::Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = 500.0;
  K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

struct Scene {
  core::Intrinsics K = intrinsics();
  std::vector<features::Segment> segments;  // 0..11 vertical, 12..23 horizontal
  cv::Mat descriptors;

  Scene() {
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int i = 0; i < 12; ++i) {
      const float x = 40.0F + 50.0F * static_cast<float>(i);
      const float y0 = 60.0F + 7.0F * static_cast<float>(i % 4);
      segments.push_back(features::makeSegment({x, y0}, {x, y0 + 150.0F + 10.0F * static_cast<float>(i % 3)}, K));
    }
    for (int i = 0; i < 12; ++i) {
      // Rows near the principal point: |rho| <= 0.25, so J_a = mean(rho^2) < 0.1.
      const float y = 180.0F + 10.0F * static_cast<float>(i);
      const float x0 = 30.0F + 35.0F * static_cast<float>(i % 5);
      segments.push_back(features::makeSegment({x0, y}, {x0 + 180.0F + 15.0F * static_cast<float>(i % 4), y}, K));
    }
    descriptors.create(static_cast<int>(segments.size()), 36, CV_8U);
    for (int r = 0; r < descriptors.rows; ++r) {
      for (int c = 0; c < descriptors.cols; ++c)
        descriptors.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(byte(rng));
    }
  }

  // The segments listed, the vertical ones shifted right by shift_px.
  features::Features view(int first, int last, float shift_px = 0.0F) const {
    features::Features f;
    f.kind = features::DescriptorKind::FastLbd;
    f.width = K.width;
    f.height = K.height;
    f.descriptors.create(last - first, descriptors.cols, CV_8U);
    for (int i = first; i < last; ++i) {
      const features::Segment& s = segments[static_cast<std::size_t>(i)];
      const bool vertical = i < 12;
      const cv::Point2f d(vertical ? shift_px : 0.0F, 0.0F);
      f.segments.push_back(features::makeSegment(s.a + d, s.b + d, K));
      descriptors.row(i).copyTo(f.descriptors.row(i - first));
    }
    return f;
  }

  // Three key images of all 24 segments; with `headings`, one per key image, they carry
  // poses with those headings (rad): the taught turn of map::Route.
  map::Map makeMap(std::vector<double> headings = {}) const {
    map::Map m(K, map::MapParams{});
    for (int k = 0; k < 3; ++k) {
      map::KeyImage key;
      key.frame = k;
      key.features = view(0, 24);
      if (!headings.empty()) key.pose = core::Pose2{0.0, 0.0, headings.at(static_cast<std::size_t>(k))};
      m.appendKeyImage(std::move(key));
    }
    return m;
  }
};

inline core::Timestamp at(double t) {
  return core::Timestamp(core::fromSeconds(t));
}

}  // namespace linenav::test
