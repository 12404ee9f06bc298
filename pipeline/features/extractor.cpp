// SPDX-License-Identifier: MIT
// EdgeDrawing detection, polarity orientation, geometry and description of line segments.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <opencv2/line_descriptor.hpp>
#include <opencv2/ximgproc/edge_drawing.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/features/undistort.hpp"

namespace linenav::features {

struct Extractor::Impl {
  cv::Ptr<cv::ximgproc::EdgeDrawing> ed;
  cv::Ptr<cv::line_descriptor::BinaryDescriptor> lbd;
  FastLbd fast_lbd;
  std::vector<cv::Vec4f> raw;
  std::vector<int> order;
  std::vector<cv::line_descriptor::KeyLine> keylines;
  std::optional<LensUndistortion> lens;  // set when the intrinsics carry distortion
  cv::Mat smoothed;                      // describe_smoothing > 0: the image described

  explicit Impl(const FastLbdOptions& o) : fast_lbd(o) {}
};

namespace {

// Mean of I(p + 2n) - I(p - 2n) over points along the segment, with n = (d_y, -d_x): positive
// when the brighter side is where our orientation convention wants it.
double polarity(const cv::Mat& gray, cv::Point2f a, cv::Point2f b) {
  const cv::Point2f d = b - a;
  const float len = std::hypot(d.x, d.y);
  if (len <= 0.0F) return 0.0;
  const cv::Point2f u = d * (1.0F / len);
  const cv::Point2f n(u.y, -u.x);
  const int samples = std::clamp(static_cast<int>(len / 4.0F), 4, 24);
  double sum = 0.0;
  for (int i = 0; i < samples; ++i) {
    const cv::Point2f p = a + d * ((static_cast<float>(i) + 0.5F) / static_cast<float>(samples));
    const cv::Point2f pp = p + n * 2.0F;
    const cv::Point2f pm = p - n * 2.0F;
    const int xp = std::clamp(static_cast<int>(std::lround(pp.x)), 0, gray.cols - 1);
    const int yp = std::clamp(static_cast<int>(std::lround(pp.y)), 0, gray.rows - 1);
    const int xm = std::clamp(static_cast<int>(std::lround(pm.x)), 0, gray.cols - 1);
    const int ym = std::clamp(static_cast<int>(std::lround(pm.y)), 0, gray.rows - 1);
    sum += static_cast<double>(gray.at<std::uint8_t>(yp, xp)) - gray.at<std::uint8_t>(ym, xm);
  }
  return sum;
}

}  // namespace

ExtractorOptions ExtractorOptions::fromConfig(const core::FeaturesConfig& c) {
  ExtractorOptions o;
  o.describe_smoothing = c.describe_smoothing_px;
  return o;
}

Extractor::Extractor(const core::Intrinsics& K, ExtractorOptions options)
    : K_(K), options_(options), impl_(std::make_unique<Impl>(options.fast_lbd)) {
  if (!K_.valid()) {
    throw std::invalid_argument("features::Extractor: intrinsics invalid (need width, height > 0 and fx, fy > 0)");
  }
  if (!(options_.min_length_px >= 2.0F)) {
    throw std::invalid_argument("features::Extractor: min_length_px = " + std::to_string(options_.min_length_px) +
                                ": must be >= 2");
  }
  if (!(options_.describe_smoothing >= 0.0 && options_.describe_smoothing <= 10.0)) {
    throw std::invalid_argument("features::Extractor: describe_smoothing = " +
                                std::to_string(options_.describe_smoothing) + ": must be in [0, 10] px");
  }
  if (options_.max_lines < 0) {
    throw std::invalid_argument("features::Extractor: max_lines = " + std::to_string(options_.max_lines) +
                                ": must be >= 0");
  }
  impl_->ed = cv::ximgproc::createEdgeDrawing();
  cv::ximgproc::EdgeDrawing::Params p;
  p.MinLineLength = static_cast<int>(std::ceil(options_.min_length_px));
  p.GradientThresholdValue = options_.gradient_threshold;
  p.AnchorThresholdValue = options_.anchor_threshold;
  p.ScanInterval = options_.scan_interval;
  p.Sigma = options_.sigma;
  p.NFAValidation = options_.nfa_validation;
  p.LineFitErrorThreshold = options_.line_fit_error;
  impl_->ed->setParams(p);
  if (K_.hasDistortion()) impl_->lens.emplace(K_);
  if (options_.descriptor == DescriptorKind::OpenCvLbd) {
    impl_->lbd = cv::line_descriptor::BinaryDescriptor::createBinaryDescriptor();
  }
}

Extractor::~Extractor() = default;
Extractor::Extractor(Extractor&&) noexcept = default;
Extractor& Extractor::operator=(Extractor&&) noexcept = default;

void Extractor::detect(const cv::Mat& gray, Features& out) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("features::Extractor: image must be 8-bit grey (CV_8UC1)");
  if (gray.cols != K_.width || gray.rows != K_.height) {
    throw std::invalid_argument("features::Extractor: image is " + std::to_string(gray.cols) + "x" +
                                std::to_string(gray.rows) + ", intrinsics say " + std::to_string(K_.width) + "x" +
                                std::to_string(K_.height));
  }
  Impl& im = *impl_;
  // Lines are detected on the undistorted image; its camera keeps K_'s fx, fy, cx, cy, so
  // makeSegment(.., K_) below gives (rho, theta) of the undistorted model (undistort.hpp).
  const cv::Mat& image = im.lens ? im.lens->apply(gray) : gray;
  im.ed->detectEdges(image);
  im.ed->detectLines(im.raw);

  im.order.clear();
  for (std::size_t i = 0; i < im.raw.size(); ++i) {
    const cv::Vec4f& r = im.raw[i];
    if (im.lens && !im.lens->covers({r[0], r[1]}, {r[2], r[3]})) continue;
    if (std::hypot(r[2] - r[0], r[3] - r[1]) >= options_.min_length_px) im.order.push_back(static_cast<int>(i));
  }
  auto length = [&](int i) { return std::hypot(im.raw[i][2] - im.raw[i][0], im.raw[i][3] - im.raw[i][1]); };
  std::stable_sort(im.order.begin(), im.order.end(), [&](int x, int y) { return length(x) > length(y); });
  if (options_.max_lines > 0 && im.order.size() > static_cast<std::size_t>(options_.max_lines)) {
    im.order.resize(static_cast<std::size_t>(options_.max_lines));
  }

  out.segments.clear();
  out.width = gray.cols;
  out.height = gray.rows;
  out.kind = options_.descriptor;
  for (int i : im.order) {
    cv::Point2f a(im.raw[i][0], im.raw[i][1]);
    cv::Point2f b(im.raw[i][2], im.raw[i][3]);
    if (polarity(image, a, b) < 0.0) std::swap(a, b);
    out.segments.push_back(makeSegment(a, b, K_));
  }
}

void Extractor::describe(const cv::Mat& input, Features& out) {
  Impl& im = *impl_;
  // The segments were detected on the undistorted image of the last detect().
  const cv::Mat* described = im.lens ? &im.lens->last() : &input;
  if (options_.describe_smoothing > 0.0) {
    cv::GaussianBlur(*described, im.smoothed, cv::Size(0, 0), options_.describe_smoothing);
    described = &im.smoothed;
  }
  const cv::Mat& gray = *described;
  if (out.segments.empty()) {
    out.descriptors.create(0, options_.descriptor == DescriptorKind::FastLbd ? im.fast_lbd.descriptorBytes() : 32,
                           CV_8UC1);
    return;
  }
  if (options_.descriptor == DescriptorKind::FastLbd) {
    im.fast_lbd.compute(gray, out.segments, out.descriptors);
    return;
  }
  im.keylines.resize(out.segments.size());
  for (std::size_t i = 0; i < out.segments.size(); ++i) {
    const Segment& s = out.segments[i];
    cv::line_descriptor::KeyLine& k = im.keylines[i];
    k.startPointX = k.sPointInOctaveX = s.a.x;
    k.startPointY = k.sPointInOctaveY = s.a.y;
    k.endPointX = k.ePointInOctaveX = s.b.x;
    k.endPointY = k.ePointInOctaveY = s.b.y;
    k.angle = std::atan2(s.b.y - s.a.y, s.b.x - s.a.x);
    k.lineLength = s.length;
    k.numOfPixels = static_cast<int>(std::lround(std::max(std::abs(s.b.x - s.a.x), std::abs(s.b.y - s.a.y)))) + 1;
    k.pt = (s.a + s.b) * 0.5F;
    k.size = std::abs((s.b.x - s.a.x) * (s.b.y - s.a.y));
    k.response = s.length / static_cast<float>(std::max(gray.cols, gray.rows));
    k.octave = 0;
    k.class_id = static_cast<int>(i);
  }
  im.lbd->compute(gray, im.keylines, out.descriptors);
}

void Extractor::extract(const cv::Mat& gray, Features& out) {
  detect(gray, out);
  describe(gray, out);
}

Features Extractor::extract(const cv::Mat& gray) {
  Features f;
  extract(gray, f);
  return f;
}

}  // namespace linenav::features
