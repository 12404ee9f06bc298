// SPDX-License-Identifier: MIT
// Procedural textures for the simulated world, pre-generated as mip-mapped float images.
//
// Guarantees: the same TextureSpec always gives the same pixels (seeded, no global RNG);
// repeating textures have power-of-two sizes so they tile seamlessly; every mip level is
// the area average of the one below, so a surface keeps its mean brightness at any distance
// and fine detail (tile grout, text bars) fades out instead of aliasing into false edges.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

struct Texture {
  struct Level {
    const std::uint8_t* data = nullptr;
    int cols = 0;
    int rows = 0;
    int stride = 0;  // bytes per row
  };
  // levels[0] full resolution; gray 0..255, stored as bytes: a quarter of the cache
  // footprint of floats, and the frames are 8-bit anyway.
  std::vector<cv::Mat1b> levels;
  std::vector<Level> views;  // raw views of `levels` for the sampling loop
  double texels_per_m_x = 128.0;  // at level 0, along the patch's u
  double texels_per_m_y = 128.0;  // at level 0, along the patch's v
  bool wrap = true;               // repeat (power-of-two sizes) or clamp to the edge

  // Bilinear sample at level-0 texel coordinates (x right, y down) on mip level `level`.
  [[nodiscard]] [[gnu::always_inline]] inline float sample(float x, float y, int level) const noexcept;
  [[nodiscard]] int maxLevel() const noexcept { return static_cast<int>(views.size()) - 1; }
};

// Inline: this is the renderer's innermost call.
inline float Texture::sample(float x, float y, int level) const noexcept {
  level = level < maxLevel() ? level : maxLevel();
  const Level& img = views[static_cast<std::size_t>(level)];
  const float scale = 1.0f / static_cast<float>(1 << level);
  // Texel centres sit at integer + 0.5.
  const float fx = x * scale - 0.5f;
  const float fy = y * scale - 0.5f;
  // floor() without the libm call: truncate, then step down for negatives.
  int x0 = static_cast<int>(fx);
  int y0 = static_cast<int>(fy);
  x0 -= fx < static_cast<float>(x0) ? 1 : 0;
  y0 -= fy < static_cast<float>(y0) ? 1 : 0;
  const float ax = fx - static_cast<float>(x0);
  const float ay = fy - static_cast<float>(y0);
  int x1 = x0 + 1;
  int y1 = y0 + 1;
  if (wrap) {
    const int mx = img.cols - 1;
    const int my = img.rows - 1;
    x0 &= mx;
    x1 &= mx;
    y0 &= my;
    y1 &= my;
  } else {
    const int mx = img.cols - 1;
    const int my = img.rows - 1;
    x0 = x0 < 0 ? 0 : (x0 > mx ? mx : x0);
    x1 = x1 < 0 ? 0 : (x1 > mx ? mx : x1);
    y0 = y0 < 0 ? 0 : (y0 > my ? my : y0);
    y1 = y1 < 0 ? 0 : (y1 > my ? my : y1);
  }
  const std::uint8_t* r0 = img.data + static_cast<std::ptrdiff_t>(y0) * img.stride;
  const std::uint8_t* r1 = img.data + static_cast<std::ptrdiff_t>(y1) * img.stride;
  const float a = r0[x0], b = r0[x1], c = r1[x0], d = r1[x1];
  const float top = a + ax * (b - a);
  const float bottom = c + ax * (d - c);
  return top + ay * (bottom - top);
}

[[nodiscard]] Texture makeTexture(const TextureSpec& spec);

}  // namespace linenav::sim
