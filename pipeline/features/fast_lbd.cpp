// SPDX-License-Identifier: MIT
// Line band descriptor with a fixed number of samples along the segment (see fast_lbd.hpp).
#include "linenav/pipeline/features/fast_lbd.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace linenav::features {

namespace {

// Adds one column of the sample grid to the per-row sums of the positive and negative parts of
// the gradient along d and along n (sums[k * rows + r], k = d+, d-, n+, n-). (xs, ys) are the
// column's sample positions; `grad` packs (gx, gy) of a pixel into one word. Rows are
// independent sums, so the loop vectorizes across them while every sum still adds its columns
// in order. `Checked` makes samples outside the image add nothing (nearest pixel; the bounds
// test in float keeps the truncation below a rounding); unchecked is for columns known inside.
template <bool Checked>
[[gnu::always_inline]] inline void accumulateColumn(const std::uint32_t* __restrict grad, int stride, float max_x, float max_y,
                      cv::Point2f d, cv::Point2f n, int rows, const float* __restrict xs,
                      const float* __restrict ys, float* __restrict sums) {
  float* __restrict d_pos = sums;
  float* __restrict d_neg = sums + rows;
  float* __restrict n_pos = sums + 2 * rows;
  float* __restrict n_neg = sums + 3 * rows;
  for (int r = 0; r < rows; ++r) {
    const float x = xs[r];
    const float y = ys[r];
    // x, y >= -0.5 on both paths (checked, or inside the image), where truncating x + 0.5
    // rounds to nearest; lround would put a libm call in the per-sample loop.
    int ix = static_cast<int>(x + 0.5F);  // NOLINT(bugprone-incorrect-roundings)
    int iy = static_cast<int>(y + 0.5F);  // NOLINT(bugprone-incorrect-roundings)
    std::uint32_t v = 0;
    if constexpr (Checked) {
      const bool ok = x >= -0.5F && y >= -0.5F && x < max_x && y < max_y;
      ix = ok ? ix : 0;
      iy = ok ? iy : 0;
      v = grad[iy * stride + ix];
      v = ok ? v : 0U;  // a zero gradient adds (+-)0 to every sum, as skipping the sample would
    } else {
      v = grad[iy * stride + ix];
    }
    const float gx = static_cast<float>(static_cast<std::int16_t>(v & 0xFFFFU));
    const float gy = static_cast<float>(static_cast<std::int16_t>(v >> 16));
    const float gd = gx * d.x + gy * d.y;
    const float gn = gx * n.x + gy * n.y;
    d_pos[r] += std::max(gd, 0.0F);
    d_neg[r] += std::max(-gd, 0.0F);
    n_pos[r] += std::max(gn, 0.0F);
    n_neg[r] += std::max(-gn, 0.0F);
  }
}

}  // namespace

FastLbd::FastLbd(FastLbdOptions options) : options_(options) {
  if (options_.bands < 2 || options_.band_width < 1 || options_.columns < 1) {
    throw std::invalid_argument("FastLbd: bands must be >= 2, band_width and columns >= 1");
  }
  const int m = options_.bands;
  const int w = options_.band_width;
  const int pairs = m * (m - 1) / 2;
  bytes_ = pairs;  // 8 components per pair = one byte per pair
  const int rows = m * w;
  const double half = 0.5 * (rows - 1);
  const double sigma_g = half;  // Zhang and Koch: sigma_g = (m w - 1) / 2
  row_weight_.resize(rows);
  for (int r = 0; r < rows; ++r) {
    const double o = r - half;
    row_weight_[r] = static_cast<float>(std::exp(-o * o / (2.0 * sigma_g * sigma_g)));
  }
  // Local weight of a row as seen from each band's centre (sigma_l = w), over the band and its
  // two neighbours.
  band_weight_.assign(static_cast<std::size_t>(m) * rows, 0.0F);
  for (int j = 0; j < m; ++j) {
    const double centre = j * w + 0.5 * (w - 1);
    for (int r = std::max(0, (j - 1) * w); r < std::min(rows, (j + 2) * w); ++r) {
      const double d = r - centre;
      band_weight_[static_cast<std::size_t>(j) * rows + r] = static_cast<float>(std::exp(-d * d / (2.0 * w * w)));
    }
  }
  rows_.resize(static_cast<std::size_t>(rows) * 4);
  xs_.resize(static_cast<std::size_t>(rows));
  ys_.resize(static_cast<std::size_t>(rows));
  band_desc_.resize(static_cast<std::size_t>(m) * 8);
}

void FastLbd::compute(const cv::Mat& gray, std::span<const Segment> segments, cv::Mat& descriptors) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("FastLbd::compute: image must be CV_8UC1");
  // Both 3x3 Sobel derivatives in one pass, then (gx, gy) packed per pixel: a sample reads one
  // word instead of touching two images.
  cv::spatialGradient(gray, gx_, gy_, 3, cv::BORDER_DEFAULT);
  grad_.create(gray.rows, gray.cols, CV_32SC1);
  const int width = gray.cols;
  for (int y = 0; y < gray.rows; ++y) {
    const std::int16_t* gx = gx_.ptr<std::int16_t>(y);
    const std::int16_t* gy = gy_.ptr<std::int16_t>(y);
    std::uint32_t* g = grad_.ptr<std::uint32_t>(y);
    for (int x = 0; x < width; ++x) {
      g[x] = static_cast<std::uint32_t>(static_cast<std::uint16_t>(gx[x])) |
             (static_cast<std::uint32_t>(static_cast<std::uint16_t>(gy[x])) << 16);
    }
  }
  descriptors.create(static_cast<int>(segments.size()), bytes_, CV_8UC1);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    describe(segments[i], descriptors.ptr<std::uint8_t>(static_cast<int>(i)));
  }
}

// Also built for AVX2 and picked at load time when the CPU has it: the sample loop then works
// on 8 rows per instruction instead of 4 (BM_Describe 2.04 -> 1.42 ms CPU, interleaved run).
// AVX2 does not bring FMA, so no multiply-add is contracted and every lane performs the same
// float operations in the same order as the baseline build: the descriptors are bit-identical
// (checked on the benchmark images and the ViSP sequence, 4816 descriptors).
// Not under ThreadSanitizer: the clones' ifunc resolver runs before TSan's runtime is up
// and the test binaries crash before main.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
__attribute__((target_clones("avx2", "default")))
#endif
void FastLbd::describe(const Segment& s, std::uint8_t* out) {
  const int m = options_.bands;
  const int w = options_.band_width;
  const int rows = m * w;
  const float half = 0.5F * static_cast<float>(rows - 1);
  const int cols = options_.columns;
  const int width = grad_.cols;
  const int height = grad_.rows;
  const cv::Point2f d = s.direction;
  const cv::Point2f n(d.y, -d.x);  // towards the brighter side
  std::fill(rows_.begin(), rows_.end(), 0.0F);

  const cv::Point2f step = (s.b - s.a) * (1.0F / static_cast<float>(cols));
  const float max_x = static_cast<float>(width) - 0.5F;
  const float max_y = static_cast<float>(height) - 0.5F;
  // The grid is the affine image of a rectangle, so it lies inside the image when its four
  // corners do; one pixel of margin covers the rounding of the accumulated positions.
  bool inside = true;
  {
    const cv::Point2f first = s.a + step * 0.5F - n * half;
    const cv::Point2f corners[4] = {first, first + n * (2.0F * half), first + step * static_cast<float>(cols - 1),
                                    first + step * static_cast<float>(cols - 1) + n * (2.0F * half)};
    for (const cv::Point2f& c : corners) {
      inside = inside && c.x >= 0.5F && c.y >= 0.5F && c.x < max_x - 1.0F && c.y < max_y - 1.0F;
    }
  }
  const std::uint32_t* grad = grad_.ptr<std::uint32_t>(0);
  const int stride = static_cast<int>(grad_.step1());  // 640 x 480 images: the index fits an int
  float* xs = xs_.data();
  float* ys = ys_.data();
  cv::Point2f q = s.a + step * 0.5F;
  for (int c = 0; c < cols; ++c, q += step) {
    // Positions accumulated row by row exactly as p = q - half n, p += n, so that the samples
    // are the same pixels whatever the loop order or vector width.
    cv::Point2f p = q - n * half;
    for (int r = 0; r < rows; ++r, p += n) {
      xs[r] = p.x;
      ys[r] = p.y;
    }
    if (inside) {
      accumulateColumn<false>(grad, stride, max_x, max_y, d, n, rows, xs, ys, rows_.data());
    } else {
      accumulateColumn<true>(grad, stride, max_x, max_y, d, n, rows, xs, ys, rows_.data());
    }
  }

  for (int j = 0; j < m; ++j) {
    float mean[4] = {0, 0, 0, 0};
    float sq[4] = {0, 0, 0, 0};
    int count = 0;
    const float* lw = &band_weight_[static_cast<std::size_t>(j) * rows];
    for (int r = std::max(0, (j - 1) * w); r < std::min(rows, (j + 2) * w); ++r) {
      const float wgt = lw[r] * row_weight_[r];
      for (int k = 0; k < 4; ++k) {
        const float v = wgt * rows_[static_cast<std::size_t>(k * rows + r)];
        mean[k] += v;
        sq[k] += v * v;
      }
      ++count;
    }
    float* bd = &band_desc_[static_cast<std::size_t>(j) * 8];
    for (int k = 0; k < 4; ++k) {
      const float mu = mean[k] / static_cast<float>(count);
      bd[k] = mu;
      bd[4 + k] = std::sqrt(std::max(sq[k] / static_cast<float>(count) - mu * mu, 0.0F));
    }
  }

  // Normalize the mean part and the deviation part separately, clamp at 0.4 against a single
  // strong gradient dominating, and normalize again (as for LBD).
  for (int part = 0; part < 2; ++part) {
    for (int pass = 0; pass < 2; ++pass) {
      float norm = 0.0F;
      for (int j = 0; j < m; ++j) {
        for (int k = 0; k < 4; ++k) norm += band_desc_[j * 8 + part * 4 + k] * band_desc_[j * 8 + part * 4 + k];
      }
      const float inv = norm > 0.0F ? 1.0F / std::sqrt(norm) : 0.0F;
      for (int j = 0; j < m; ++j) {
        for (int k = 0; k < 4; ++k) {
          float& v = band_desc_[j * 8 + part * 4 + k];
          v *= inv;
          if (pass == 0) v = std::min(v, 0.4F);
        }
      }
    }
  }

  int byte = 0;
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      std::uint8_t bits = 0;
      for (int k = 0; k < 8; ++k) {
        if (band_desc_[i * 8 + k] > band_desc_[j * 8 + k]) bits |= static_cast<std::uint8_t>(1U << k);
      }
      out[byte++] = bits;
    }
  }
}

}  // namespace linenav::features
