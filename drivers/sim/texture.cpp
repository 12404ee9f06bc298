// SPDX-License-Identifier: MIT
// Procedural textures: plaster, tiles, doors, posters with text-like bars, light panels,
// furniture surfaces. Drawn once with OpenCV, then mip-mapped.
#include "linenav/drivers/sim/texture.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace linenav::sim {

namespace {

// Gaussian blur that treats the image as periodic (OpenCV's filters have no wrap border).
void wrapBlur(cv::Mat1f& img, double sigma_x, double sigma_y) {
  const int px = std::min(img.cols - 1, static_cast<int>(std::ceil(sigma_x * 4)) + 1);
  const int py = std::min(img.rows - 1, static_cast<int>(std::ceil(sigma_y * 4)) + 1);
  cv::Mat1f padded;
  cv::copyMakeBorder(img, padded, py, py, px, px, cv::BORDER_WRAP);
  cv::GaussianBlur(padded, padded, cv::Size(0, 0), sigma_x, sigma_y, cv::BORDER_REFLECT);
  padded(cv::Rect(px, py, img.cols, img.rows)).copyTo(img);
}

// Low-frequency noise that tiles: blur with wrap-around borders.
cv::Mat1f smoothNoise(int w, int h, double sigma_px, double amplitude, cv::RNG& rng) {
  cv::Mat1f n(h, w);
  rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
  wrapBlur(n, sigma_px, sigma_px);
  double lo = 0, hi = 0;
  cv::minMaxLoc(n, &lo, &hi);
  const double scale = hi > lo ? 2.0 * amplitude / (hi - lo) : 0.0;
  n = (n - (lo + hi) / 2) * scale;
  return n;
}

cv::Mat1f fineNoise(int w, int h, double amplitude, cv::RNG& rng) {
  cv::Mat1f n(h, w);
  rng.fill(n, cv::RNG::NORMAL, 0.0, amplitude);
  return n;
}

void fillRect(cv::Mat1f& img, double x0, double y0, double x1, double y1, float value) {
  const int a = std::clamp(static_cast<int>(std::lround(x0)), 0, img.cols);
  const int b = std::clamp(static_cast<int>(std::lround(x1)), 0, img.cols);
  const int c = std::clamp(static_cast<int>(std::lround(y0)), 0, img.rows);
  const int d = std::clamp(static_cast<int>(std::lround(y1)), 0, img.rows);
  if (b > a && d > c) img(cv::Rect(a, c, b - a, d - c)).setTo(value);
}

void frameRect(cv::Mat1f& img, double x0, double y0, double x1, double y1, double t, float value) {
  fillRect(img, x0, y0, x1, y0 + t, value);
  fillRect(img, x0, y1 - t, x1, y1, value);
  fillRect(img, x0, y0, x0 + t, y1, value);
  fillRect(img, x1 - t, y0, x1, y1, value);
}

// Rows of dark bars of random length: reads like text to an edge detector.
void textBlock(cv::Mat1f& img, double x0, double y0, double x1, double y1, double bar, float ink, cv::RNG& rng) {
  for (double y = y0; y + bar <= y1; y += bar * 2.2) {
    double x = x0;
    while (x < x1) {
      const double len = (x1 - x0) * rng.uniform(0.12, 0.45);
      const double end = std::min(x + len, x1);
      if (end - x > bar * 2) fillRect(img, x, y, end, y + bar, ink);
      x = end + bar * rng.uniform(1.2, 2.5);
    }
  }
}

int pow2AtLeast(double v) {
  int p = 16;
  while (p < v && p < 2048) p *= 2;
  return p;
}

cv::Mat1f plaster(cv::RNG& rng) {
  const int n = 512;
  cv::Mat1f img(n, n, 196.0f);
  img += smoothNoise(n, n, 24.0, 5.0, rng);
  img += smoothNoise(n, n, 3.0, 2.0, rng);
  // No per-texel noise: it adds no edges, only bytes to every recorded frame.
  return img;
}

cv::Mat1f floorTiles(cv::RNG& rng, int tile_px, int tiles) {
  const int n = tile_px * tiles;
  cv::Mat1f img(n, n);
  for (int ty = 0; ty < tiles; ++ty) {
    for (int tx = 0; tx < tiles; ++tx) {
      const float base = static_cast<float>(rng.uniform(128.0, 162.0));
      img(cv::Rect(tx * tile_px, ty * tile_px, tile_px, tile_px)).setTo(base);
    }
  }
  img += smoothNoise(n, n, 6.0, 6.0, rng);
  // (no per-texel noise, as for plaster)
  const int grout = std::max(2, tile_px / 40);
  for (int k = 0; k < tiles; ++k) {
    fillRect(img, k * tile_px, 0, k * tile_px + grout, n, 72.0f);
    fillRect(img, 0, k * tile_px, n, k * tile_px + grout, 72.0f);
  }
  return img;
}

cv::Mat1f ceilingTiles(cv::RNG& rng, int tile_px, int tiles) {
  const int n = tile_px * tiles;
  cv::Mat1f img(n, n, 214.0f);
  img += fineNoise(n, n, 3.0, rng);  // mineral-fibre speckle
  wrapBlur(img, 0.8, 0.8);
  for (int k = 0; k < tiles; ++k) {
    fillRect(img, k * tile_px, 0, k * tile_px + 3, n, 150.0f);
    fillRect(img, 0, k * tile_px, n, k * tile_px + 3, 150.0f);
  }
  return img;
}

cv::Mat1f door(cv::RNG& rng, int w, int h) {
  cv::Mat1f img(h, w, static_cast<float>(rng.uniform(105.0, 135.0)));
  // Vertical wood grain: noise stretched along y.
  cv::Mat1f grain(h, w);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 8.0);
  cv::GaussianBlur(grain, grain, cv::Size(0, 0), 1.0, 30.0);
  img += grain;
  const double m = w * 0.14;
  const float line = img(0, 0) - 38.0f;
  frameRect(img, m, h * 0.06, w - m, h * 0.46, 3, line);
  frameRect(img, m, h * 0.54, w - m, h * 0.94, 3, line);
  // Handle and lock plate at 1 m (h is 2.05 m nominal).
  fillRect(img, w * 0.80, h * 0.50, w * 0.88, h * 0.535, 40.0f);
  fillRect(img, w * 0.66, h * 0.505, w * 0.88, h * 0.52, 30.0f);
  // Door number sign.
  fillRect(img, w * 0.35, h * 0.12, w * 0.65, h * 0.19, 225.0f);
  textBlock(img, w * 0.38, h * 0.135, w * 0.62, h * 0.175, std::max(2.0, h * 0.012), 40.0f, rng);
  return img;
}

cv::Mat1f poster(cv::RNG& rng, int w, int h) {
  const float paper = static_cast<float>(rng.uniform(215.0, 240.0));
  cv::Mat1f img(h, w, paper);
  const double m = std::max(3.0, w * 0.05);
  const int layout = rng.uniform(0, 3);
  const float header = static_cast<float>(rng.uniform(25.0, 90.0));
  fillRect(img, 0, 0, w, h * 0.16, header);
  textBlock(img, m, h * 0.04, w * 0.75, h * 0.12, std::max(2.0, h * 0.025), 235.0f, rng);
  const double bar = std::max(2.0, h * 0.014);
  if (layout == 0) {  // picture on top, text below
    fillRect(img, m, h * 0.2, w - m, h * 0.55, static_cast<float>(rng.uniform(60.0, 150.0)));
    fillRect(img, w * 0.3, h * 0.28, w * 0.7, h * 0.48, static_cast<float>(rng.uniform(150.0, 210.0)));
    textBlock(img, m, h * 0.6, w - m, h * 0.95, bar, 45.0f, rng);
  } else if (layout == 1) {  // two columns of text
    textBlock(img, m, h * 0.22, w * 0.48, h * 0.95, bar, 45.0f, rng);
    fillRect(img, w * 0.52, h * 0.22, w - m, h * 0.6, static_cast<float>(rng.uniform(70.0, 140.0)));
    textBlock(img, w * 0.52, h * 0.65, w - m, h * 0.95, bar, 45.0f, rng);
  } else {  // chart with bars
    const int bars = rng.uniform(4, 8);
    for (int i = 0; i < bars; ++i) {
      const double x0 = m + (w - 2 * m) * i / bars;
      const double top = h * rng.uniform(0.25, 0.5);
      fillRect(img, x0 + 2, top, x0 + (w - 2 * m) / bars - 2, h * 0.62, static_cast<float>(rng.uniform(40.0, 120.0)));
    }
    textBlock(img, m, h * 0.68, w - m, h * 0.95, bar, 45.0f, rng);
  }
  frameRect(img, 0, 0, w, h, std::max(1.5, w * 0.01), 120.0f);
  img += fineNoise(w, h, 1.5, rng);
  return img;
}

cv::Mat1f light(int w, int h) {
  cv::Mat1f img(h, w, 252.0f);
  frameRect(img, 0, 0, w, h, std::max(3.0, w * 0.05), 165.0f);
  // Louvre: three lamps behind a grid.
  for (int k = 1; k < 4; ++k) fillRect(img, w * k / 4.0 - 2, 0, w * k / 4.0 + 2, h, 200.0f);
  return img;
}

cv::Mat1f cardboard(cv::RNG& rng, int w, int h) {
  cv::Mat1f img(h, w, static_cast<float>(rng.uniform(120.0, 150.0)));
  img += smoothNoise(w, h, 8.0, 4.0, rng);
  fillRect(img, 0, h * 0.45, w, h * 0.55, img(0, 0) - 28.0f);  // tape
  if (w > 40 && h > 40) {  // shipping label
    fillRect(img, w * 0.1, h * 0.12, w * 0.45, h * 0.38, 228.0f);
    textBlock(img, w * 0.13, h * 0.16, w * 0.42, h * 0.34, std::max(2.0, h * 0.02), 50.0f, rng);
  }
  return img;
}

cv::Mat1f cabinet(cv::RNG& rng, int w, int h) {
  cv::Mat1f img(h, w, static_cast<float>(rng.uniform(95.0, 125.0)));
  img += fineNoise(w, h, 1.5, rng);
  if (h > 60 && w > 30) {
    const int drawers = std::max(2, h / 120);
    for (int i = 1; i < drawers; ++i) {
      const int y = h * i / drawers;  // whole pixels: the gaps between drawers fall on rows
      fillRect(img, 0, y - 2, w, y + 2, 55.0f);
    }
    for (int i = 0; i < drawers; ++i) {
      const double cy = h * (i + 0.3) / drawers;
      fillRect(img, w * 0.4, cy, w * 0.6, cy + 5, 200.0f);
    }
  }
  return img;
}

cv::Mat1f concrete(cv::RNG& rng, int w, int h) {
  cv::Mat1f img(h, w, 168.0f);
  img += smoothNoise(w, h, 10.0, 7.0, rng);
  img += fineNoise(w, h, 3.0, rng);
  return img;
}

cv::Mat1f tabletop(cv::RNG& rng, int w, int h) {
  cv::Mat1f img(h, w, 150.0f);
  img += smoothNoise(w, h, 5.0, 5.0, rng);
  frameRect(img, 0, 0, w, h, 3, 80.0f);
  return img;
}

cv::Mat1f person(cv::RNG& rng, int w, int h) {
  cv::Mat1f img(h, w, static_cast<float>(rng.uniform(30.0, 90.0)));  // trousers
  fillRect(img, 0, 0, w, h * 0.55, static_cast<float>(rng.uniform(90.0, 220.0)));  // shirt
  fillRect(img, w * 0.3, 0, w * 0.7, h * 0.13, static_cast<float>(rng.uniform(120.0, 190.0)));  // head
  fillRect(img, 0, h * 0.2, w, h * 0.26, static_cast<float>(rng.uniform(40.0, 200.0)));  // stripe
  img += fineNoise(w, h, 3.0, rng);
  return img;
}

cv::Mat1f radiator(int w, int h) {
  // Panel radiator: vertical fins every 4 cm between a top and a bottom header.
  cv::Mat1f img(h, w, 205.0f);
  const double fin = std::max(4.0, w / std::max(1.0, w / 8.0));
  for (double x = fin / 2; x < w; x += fin) fillRect(img, x, h * 0.08, x + fin * 0.35, h * 0.92, 150.0f);
  fillRect(img, 0, 0, w, h * 0.05, 185.0f);
  fillRect(img, 0, h * 0.95, w, h, 185.0f);
  return img;
}

// Smooth paint: the brightness of the paint from the seed (white to mid grey-beige), only a
// faint roller mottle: the low-texture wall.
cv::Mat1f paint(cv::RNG& rng) {
  const int n = 512;
  cv::Mat1f img(n, n, static_cast<float>(rng.uniform(150.0, 215.0)));
  img += smoothNoise(n, n, 32.0, 2.5, rng);
  img += smoothNoise(n, n, 4.0, 0.8, rng);
  return img;
}

// Painted concrete blocks, 390 x 190 mm faces with 10 mm joints, each course offset by half a
// block; the paint over the joints leaves them only a little darker. Two blocks by four
// courses tile (0.8 x 0.8 m), so the image is 256 px for 0.8 m both ways.
cv::Mat1f blockwork(cv::RNG& rng) {
  const int n = 256;
  const double px = n / 0.8;  // texels per metre
  const float paint = static_cast<float>(rng.uniform(165.0, 210.0));
  cv::Mat1f img(n, n, paint);
  img += smoothNoise(n, n, 6.0, 3.0, rng);
  img += fineNoise(n, n, 1.2, rng);
  const double joint = 0.010 * px;
  for (int course = 0; course < 4; ++course) {
    const double y = course * 0.2 * px;
    fillRect(img, 0, y, n, y + joint, paint - 14.0f);
    const double offset = (course % 2) * 0.2 * px;
    for (int b = 0; b < 3; ++b) {
      const double x = offset + b * 0.4 * px;
      fillRect(img, x, y, x + joint, y + 0.2 * px, paint - 14.0f);
    }
  }
  return img;
}

// Ceramic wall tiles, 4 x 4 tiles per texture, near-white with grey grout: many strong,
// exactly repeating lines.
cv::Mat1f wallTiles(cv::RNG& rng, int tile_px) {
  const int n = tile_px * 4;
  const float glaze = static_cast<float>(rng.uniform(205.0, 232.0));
  cv::Mat1f img(n, n, glaze);
  img += fineNoise(n, n, 1.0, rng);
  const float grout = static_cast<float>(rng.uniform(120.0, 160.0));
  const int g = std::max(2, tile_px / 32);
  for (int k = 0; k < 4; ++k) {
    fillRect(img, k * tile_px, 0, k * tile_px + g, n, grout);
    fillRect(img, 0, k * tile_px, n, k * tile_px + g, grout);
  }
  return img;
}

// Sheet vinyl: a mottled floor without joints.
cv::Mat1f vinyl(cv::RNG& rng) {
  const int n = 256;
  cv::Mat1f img(n, n, static_cast<float>(rng.uniform(115.0, 150.0)));
  img += smoothNoise(n, n, 10.0, 4.0, rng);
  img += smoothNoise(n, n, 1.5, 2.0, rng);
  return img;
}

// The door of a steel locker: painted sheet with a pressed frame, two groups of ventilation
// slots, a handle with its lock and a number plate. The seed sets the paint; every locker
// of a row uses the same seed, so the row repeats exactly.
cv::Mat1f locker(cv::RNG& rng, int w, int h) {
  const float body = static_cast<float>(rng.uniform(110.0, 175.0));
  cv::Mat1f img(h, w, body);
  img += fineNoise(w, h, 1.0, rng);
  const double m = std::max(2.0, w * 0.05);
  frameRect(img, m, m, w - m, h - m, std::max(1.5, w * 0.012), body - 45.0f);  // door edge gap
  for (double top : {0.07, 0.82}) {  // ventilation slots near the top and the bottom
    for (int k = 0; k < 5; ++k) {
      const double y = h * (top + k * 0.018);
      fillRect(img, w * 0.3, y, w * 0.7, y + std::max(1.5, h * 0.007), body - 70.0f);
    }
  }
  fillRect(img, w * 0.78, h * 0.45, w * 0.86, h * 0.56, body - 60.0f);  // handle recess
  fillRect(img, w * 0.8, h * 0.48, w * 0.84, h * 0.5, 220.0f);          // lock
  fillRect(img, w * 0.35, h * 0.2, w * 0.65, h * 0.24, 230.0f);         // number plate
  return img;
}

std::vector<cv::Mat1f> mipmap(cv::Mat1f base, bool wrap) {
  std::vector<cv::Mat1f> levels{std::move(base)};
  while (levels.back().cols > 1 && levels.back().rows > 1 && levels.size() < 12) {
    const cv::Mat1f& prev = levels.back();
    cv::Mat1f next;
    if (wrap) {
      // Exact 2x2 box average keeps a power-of-two tile seamless.
      next.create(prev.rows / 2, prev.cols / 2);
      for (int y = 0; y < next.rows; ++y) {
        for (int x = 0; x < next.cols; ++x) {
          next(y, x) = 0.25f * (prev(2 * y, 2 * x) + prev(2 * y, 2 * x + 1) + prev(2 * y + 1, 2 * x) +
                                prev(2 * y + 1, 2 * x + 1));
        }
      }
    } else {
      cv::resize(prev, next, cv::Size(std::max(1, prev.cols / 2), std::max(1, prev.rows / 2)), 0, 0, cv::INTER_AREA);
    }
    levels.push_back(next);
  }
  return levels;
}

}  // namespace

Texture makeTexture(const TextureSpec& spec) {
  cv::RNG rng(0x9E3779B9u ^ (spec.seed * 2654435761u) ^ (static_cast<unsigned>(spec.kind) << 20));
  Texture tex;
  const bool sized = spec.width > 0.0 && spec.height > 0.0;
  const double extent_x = sized ? spec.width : 1.0;
  const double extent_y = sized ? spec.height : 1.0;
  auto sizedImage = [&](double density) {
    const cv::Size size(std::max(4, static_cast<int>(std::lround(extent_x * density))),
                        std::max(4, static_cast<int>(std::lround(extent_y * density))));
    tex.texels_per_m_x = size.width / extent_x;
    tex.texels_per_m_y = size.height / extent_y;
    return size;
  };
  cv::Mat1f img;
  switch (spec.kind) {
    case TextureKind::Plaster:
      tex.texels_per_m_x = tex.texels_per_m_y = 128.0;
      img = plaster(rng);
      break;
    case TextureKind::FloorTiles: {
      const double tile = spec.scale > 0 ? spec.scale : 0.5;
      tex.texels_per_m_x = tex.texels_per_m_y = 128.0 / tile;
      img = floorTiles(rng, 128, 4);
      break;
    }
    case TextureKind::CeilingTiles: {
      const double tile = spec.scale > 0 ? spec.scale : 0.6;
      tex.texels_per_m_x = tex.texels_per_m_y = 128.0 / tile;
      img = ceilingTiles(rng, 128, 4);
      break;
    }
    case TextureKind::Skirting:
      tex.texels_per_m_x = tex.texels_per_m_y = 64.0;
      img = cv::Mat1f(64, 64, 62.0f) + fineNoise(64, 64, 1.5, rng);
      break;
    case TextureKind::DoorFrame:
      tex.texels_per_m_x = tex.texels_per_m_y = 64.0;
      img = cv::Mat1f(64, 64, 78.0f) + fineNoise(64, 64, 1.5, rng);
      break;
    case TextureKind::Opening:
      tex.texels_per_m_x = tex.texels_per_m_y = 64.0;
      img = cv::Mat1f(64, 64, 28.0f) + fineNoise(64, 64, 1.0, rng);
      break;
    case TextureKind::Paint:
      tex.texels_per_m_x = tex.texels_per_m_y = 128.0;
      img = paint(rng);
      break;
    case TextureKind::Blockwork:
      tex.texels_per_m_x = tex.texels_per_m_y = 256.0 / 0.8;
      img = blockwork(rng);
      break;
    case TextureKind::WallTiles: {
      const double tile = spec.scale > 0 ? spec.scale : 0.15;
      tex.texels_per_m_x = tex.texels_per_m_y = 64.0 / tile;
      img = wallTiles(rng, 64);
      break;
    }
    case TextureKind::Vinyl:
      tex.texels_per_m_x = tex.texels_per_m_y = 128.0;
      img = vinyl(rng);
      break;
    default:
      break;
  }
  if (img.empty()) {
    // Textures that span their patch once (clamped at the edges).
    tex.wrap = false;
    const cv::Size size = [&] {
      switch (spec.kind) {
        case TextureKind::Poster: return sizedImage(320.0);
        case TextureKind::Wood: return sizedImage(180.0);
        case TextureKind::Light: return sizedImage(160.0);
        default: return sizedImage(200.0);
      }
    }();
    switch (spec.kind) {
      case TextureKind::Poster: img = poster(rng, size.width, size.height); break;
      case TextureKind::Wood: img = door(rng, size.width, size.height); break;
      case TextureKind::Light: img = light(size.width, size.height); break;
      case TextureKind::Cardboard: img = cardboard(rng, size.width, size.height); break;
      case TextureKind::Cabinet: img = cabinet(rng, size.width, size.height); break;
      case TextureKind::Concrete: img = concrete(rng, size.width, size.height); break;
      case TextureKind::Tabletop: img = tabletop(rng, size.width, size.height); break;
      case TextureKind::Person: img = person(rng, size.width, size.height); break;
      case TextureKind::Radiator: img = radiator(size.width, size.height); break;
      case TextureKind::Locker:
        img = locker(rng, size.width, size.height);
        break;
      default: img = cv::Mat1f(size, 128.0f); break;
    }
    if (!sized) {
      // A sized kind used as a repeating surface: make it a power-of-two tile.
      tex.wrap = true;
      const int p = pow2AtLeast(img.cols);
      cv::resize(img, img, cv::Size(p, p), 0, 0, cv::INTER_LINEAR);
      tex.texels_per_m_x = p;
      tex.texels_per_m_y = p;
    }
  }
  cv::min(cv::max(img, 0.0), 255.0, img);
  for (const cv::Mat1f& level : mipmap(img, tex.wrap)) {
    cv::Mat1b bytes;
    level.convertTo(bytes, CV_8U);  // rounds and saturates
    tex.levels.push_back(bytes);
  }
  for (const cv::Mat1b& level : tex.levels) {
    tex.views.push_back({level.ptr<std::uint8_t>(0), level.cols, level.rows, static_cast<int>(level.step1())});
  }
  return tex;
}

}  // namespace linenav::sim
