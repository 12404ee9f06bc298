// SPDX-License-Identifier: MIT
// Our own line band descriptor after Zhang and Koch (the paper's reference [20]): the line
// support region of m bands of w pixels each, laid across the segment, is described by the
// mean and standard deviation, over each band's rows, of the gradient split into positive and
// negative parts along and across the line; bands are then compared pairwise into bits.
//
// It differs from OpenCV's BinaryDescriptor::compute in one cost-saving way: instead of every
// pixel along the segment it samples a fixed number of columns spread over the segment, so a
// descriptor costs O(columns x rows) whatever the segment's length. Matching quality is
// measured against OpenCV's in tests/unit/pipeline/features and tests/bench/vision.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>

#include "linenav/pipeline/features/line_geometry.hpp"

namespace linenav::features {

struct FastLbdOptions {
  int bands = 9;        // m
  int band_width = 7;   // w, px
  // Samples along the segment. Measured on the synthetic corridor (tests/unit/pipeline/matching):
  // 8 columns give 553 correct-ish matches where 16 give 762 and OpenCV's every-pixel LBD 1002,
  // all at 98-99% two-view precision. Cost is linear in columns: 16 describe 261 lines in about
  // 2.3 ms with SSE and 1.6 ms with the AVX2 build (BM_Describe), OpenCV's LBD takes 14 ms.
  int columns = 16;
};

class FastLbd {
 public:
  explicit FastLbd(FastLbdOptions options = {});

  // Bytes per descriptor: one bit per band pair and component.
  [[nodiscard]] int descriptorBytes() const noexcept { return bytes_; }

  // Computes one row of `descriptors` (CV_8U, segments.size() x descriptorBytes()) per segment
  // from the image; keeps its gradient buffers between calls.
  void compute(const cv::Mat& gray, std::span<const Segment> segments, cv::Mat& descriptors);

 private:
  void describe(const Segment& s, std::uint8_t* out);

  FastLbdOptions options_;
  int bytes_ = 0;
  cv::Mat gx_;
  cv::Mat gy_;
  cv::Mat grad_;                    // CV_32S: gx in the low, gy in the high 16 bits
  std::vector<float> xs_;           // sample positions of the current column, one per row
  std::vector<float> ys_;
  std::vector<float> row_weight_;   // global Gaussian weight per row across the support region
  std::vector<float> band_weight_;  // local Gaussian weight per (band, row offset)
  std::vector<float> rows_;         // per-row sums of the four gradient parts, part-major
  std::vector<float> band_desc_;    // 8 floats per band
};

}  // namespace linenav::features
