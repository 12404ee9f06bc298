// Line band descriptor with a fixed number of samples along the segment (see fast_lbd.hpp).
#include "linenav/pipeline/features/fast_lbd.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace linenav::features {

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
  band_desc_.resize(static_cast<std::size_t>(m) * 8);
}

void FastLbd::compute(const cv::Mat& gray, std::span<const Segment> segments, cv::Mat& descriptors) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("FastLbd::compute: image must be CV_8UC1");
  cv::Sobel(gray, gx_, CV_16S, 1, 0, 3);
  cv::Sobel(gray, gy_, CV_16S, 0, 1, 3);
  descriptors.create(static_cast<int>(segments.size()), bytes_, CV_8UC1);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    describe(segments[i], descriptors.ptr<std::uint8_t>(static_cast<int>(i)));
  }
}

void FastLbd::describe(const Segment& s, std::uint8_t* out) {
  const int m = options_.bands;
  const int w = options_.band_width;
  const int rows = m * w;
  const float half = 0.5F * static_cast<float>(rows - 1);
  const int cols = options_.columns;
  const int width = gx_.cols;
  const int height = gx_.rows;
  const cv::Point2f d = s.direction;
  const cv::Point2f n(d.y, -d.x);  // towards the brighter side
  std::fill(rows_.begin(), rows_.end(), 0.0F);

  const cv::Point2f step = (s.b - s.a) * (1.0F / static_cast<float>(cols));
  cv::Point2f q = s.a + step * 0.5F;
  for (int c = 0; c < cols; ++c, q += step) {
    cv::Point2f p = q - n * half;
    for (int r = 0; r < rows; ++r, p += n) {
      const int ix = static_cast<int>(std::lround(p.x));
      const int iy = static_cast<int>(std::lround(p.y));
      if (ix < 0 || iy < 0 || ix >= width || iy >= height) continue;
      const float gx = gx_.ptr<short>(iy)[ix];
      const float gy = gy_.ptr<short>(iy)[ix];
      const float gd = gx * d.x + gy * d.y;
      const float gn = gx * n.x + gy * n.y;
      float* acc = &rows_[static_cast<std::size_t>(r) * 4];
      acc[0] += std::max(gd, 0.0F);
      acc[1] += std::max(-gd, 0.0F);
      acc[2] += std::max(gn, 0.0F);
      acc[3] += std::max(-gn, 0.0F);
    }
  }

  for (int j = 0; j < m; ++j) {
    float mean[4] = {0, 0, 0, 0};
    float sq[4] = {0, 0, 0, 0};
    int count = 0;
    const float* lw = &band_weight_[static_cast<std::size_t>(j) * rows];
    for (int r = std::max(0, (j - 1) * w); r < std::min(rows, (j + 2) * w); ++r) {
      const float wgt = lw[r] * row_weight_[r];
      const float* acc = &rows_[static_cast<std::size_t>(r) * 4];
      for (int k = 0; k < 4; ++k) {
        const float v = wgt * acc[k];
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
