// SPDX-License-Identifier: MIT
// Random line features for map and store tests: n segments with endpoints anywhere in a
// 640x480 image and random FastLbd descriptors, drawn from rng in a fixed order (so a seed
// gives the same features everywhere).
#pragma once

#include <cstdint>
#include <random>

#include "linenav/core/types.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"

namespace linenav::test {

[[nodiscard]] inline features::Features randomFeatures(std::mt19937& rng, const core::Intrinsics& K, int n) {
  std::uniform_real_distribution<float> x(0.0F, 639.0F);
  std::uniform_real_distribution<float> y(0.0F, 479.0F);
  std::uniform_int_distribution<int> byte(0, 255);
  features::Features f;
  f.kind = features::DescriptorKind::FastLbd;
  f.width = K.width;
  f.height = K.height;
  for (int i = 0; i < n; ++i) f.segments.push_back(features::makeSegment({x(rng), y(rng)}, {x(rng), y(rng)}, K));
  f.descriptors.create(n, 36, CV_8U);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < 36; ++c) f.descriptors.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(byte(rng));
  }
  return f;
}

}  // namespace linenav::test
