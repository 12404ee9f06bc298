// SPDX-License-Identifier: MIT
// Per-frame line features: EDLines segments (cv::ximgproc::EdgeDrawing), oriented by edge
// polarity, with their normalized (rho, theta) and a binary line band descriptor per segment.
// An Extractor is made once per camera and keeps its buffers across frames; the Features it
// fills are computed once per frame and then matched many times (against I_P, I_N, I_NN).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/core/types.hpp"
#include "linenav/pipeline/features/fast_lbd.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"

namespace linenav::features {

enum class DescriptorKind {
  OpenCvLbd,  // cv::line_descriptor::BinaryDescriptor::compute, 32 bytes
  FastLbd,    // FastLbd (fast_lbd.hpp), 36 bytes
};

struct Features {
  std::vector<Segment> segments;  // sorted by decreasing length
  cv::Mat descriptors;            // CV_8U, one row per segment
  DescriptorKind kind = DescriptorKind::FastLbd;
  int width = 0;   // image size, px
  int height = 0;

  [[nodiscard]] std::size_t size() const noexcept { return segments.size(); }
  [[nodiscard]] bool empty() const noexcept { return segments.empty(); }
};

struct ExtractorOptions {
  float min_length_px = 20.0F;   // shorter segments are dropped (EdgeDrawing MinLineLength too)
  int max_lines = 0;             // keep only the longest ones; 0 keeps all
  DescriptorKind descriptor = DescriptorKind::FastLbd;
  // EdgeDrawing parameters (see cv::ximgproc::EdgeDrawing::Params).
  int gradient_threshold = 20;
  int anchor_threshold = 0;
  int scan_interval = 1;
  float sigma = 1.0F;
  bool nfa_validation = true;
  double line_fit_error = 1.0;
  // Gaussian sigma (px) of a smoothing of the image the descriptors are computed on; 0
  // describes the image as detected (the paper). The band descriptor compares gradient
  // statistics of 7 px bands: a motion-blurred or noisy frame shifts them away from those of a
  // sharp key image, and smoothing both alike brings them back (conf/linenavd.yaml,
  // features.describe_smoothing_px, gives the measured effect).
  double describe_smoothing = 3.0;
  FastLbdOptions fast_lbd;

  // The defaults with the keys of the config's features section.
  [[nodiscard]] static ExtractorOptions fromConfig(const core::FeaturesConfig& c);
};

class Extractor {
 public:
  // Throws std::invalid_argument naming the field when the intrinsics or options are unusable.
  Extractor(const core::Intrinsics& K, ExtractorOptions options = {});
  ~Extractor();
  Extractor(const Extractor&) = delete;
  Extractor& operator=(const Extractor&) = delete;
  Extractor(Extractor&&) noexcept;
  Extractor& operator=(Extractor&&) noexcept;

  // Detects, orients and describes the segments of an 8-bit grey image whose size matches the
  // intrinsics, into `out` (its buffers are reused). When the intrinsics carry distortion the
  // image is undistorted first (undistort.hpp) and the segments are those of the undistorted
  // image; describe() then uses the image undistorted by the last detect().
  void extract(const cv::Mat& gray, Features& out);
  [[nodiscard]] Features extract(const cv::Mat& gray);

  // The three steps separately, for benchmarks: detection + orientation + geometry, then
  // description of the segments already in `out`.
  void detect(const cv::Mat& gray, Features& out);
  void describe(const cv::Mat& gray, Features& out);

  [[nodiscard]] const core::Intrinsics& intrinsics() const noexcept { return K_; }
  [[nodiscard]] const ExtractorOptions& options() const noexcept { return options_; }

 private:
  struct Impl;
  core::Intrinsics K_;
  ExtractorOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace linenav::features
