// SPDX-License-Identifier: MIT
// Line features: the (rho, theta) convention, polarity orientation, theta continuity and the
// extractor's input checks, on drawn images whose edges are known.
#include "linenav/pipeline/features/features.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numbers>

#include "linenav/tests/support/intrinsics.hpp"

namespace linenav::features {
namespace {

constexpr double kPi = std::numbers::pi;

// Dark image with the half-plane on the +n side of a line through (cx, cy) made bright, with
// n = (cos a, sin a) in pixels.
cv::Mat halfPlane(double a, double cx = 320.0, double cy = 240.0) {
  cv::Mat img(480, 640, CV_8U, cv::Scalar(50));
  const cv::Point2d n(std::cos(a), std::sin(a));
  const cv::Point2d d(-n.y, n.x);
  std::vector<cv::Point> poly;
  for (const cv::Point2d& p : {cv::Point2d(cx, cy) + d * 2000.0, cv::Point2d(cx, cy) + d * 2000.0 + n * 2000.0,
                               cv::Point2d(cx, cy) - d * 2000.0 + n * 2000.0, cv::Point2d(cx, cy) - d * 2000.0}) {
    poly.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  }
  cv::fillConvexPoly(img, poly, cv::Scalar(200), cv::LINE_AA);
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  return img;
}

const Segment& longest(const Features& f) {
  EXPECT_FALSE(f.empty());
  return f.segments.front();  // sorted by decreasing length
}

TEST(LineGeometry, CanonicalThetaLiesInItsRange) {
  for (double t = -10.0; t <= 10.0; t += 0.01) {
    const double c = canonicalTheta(t);
    EXPECT_GE(c, kThetaMin);
    EXPECT_LT(c, kThetaMin + 2.0 * kPi);
    EXPECT_NEAR(std::remainder(c - t, 2.0 * kPi), 0.0, 1e-9);
  }
}

TEST(LineGeometry, HomogeneousLinePassesThroughBothNormalizedEndpoints) {
  const core::Intrinsics K = test::testIntrinsics();
  const Segment s = makeSegment({100.0F, 50.0F}, {400.0F, 300.0F}, K);
  EXPECT_NEAR(std::hypot(s.l[0], s.l[1]), 1.0, 1e-12);
  EXPECT_NEAR(s.l[0] * s.an.x + s.l[1] * s.an.y + s.l[2], 0.0, 1e-9);
  EXPECT_NEAR(s.l[0] * s.bn.x + s.l[1] * s.bn.y + s.l[2], 0.0, 1e-9);
  EXPECT_NEAR(s.l[2], -s.rho, 0.0);
  EXPECT_NEAR(s.length, std::hypot(300.0, 250.0), 1e-3);
  // Eq. (7): X cos(theta) + Y sin(theta) = rho on the line.
  EXPECT_NEAR(s.an.x * std::cos(s.theta) + s.an.y * std::sin(s.theta), s.rho, 1e-9);
}

TEST(Extractor, OrientsEverySegmentWithTheBrighterSideOnItsNormal) {
  Extractor ex(test::testIntrinsics());
  for (double a = -kPi; a < kPi; a += kPi / 12.0) {
    const cv::Mat img = halfPlane(a);
    const Features f = ex.extract(img);
    ASSERT_FALSE(f.empty()) << "angle " << a;
    const Segment& s = longest(f);
    const cv::Point2f n(s.direction.y, -s.direction.x);
    const cv::Point2f mid = (s.a + s.b) * 0.5F;
    const cv::Point2f bright = mid + n * 6.0F;
    const cv::Point2f dark = mid - n * 6.0F;
    EXPECT_GT(img.at<std::uint8_t>(cvRound(bright.y), cvRound(bright.x)),
              img.at<std::uint8_t>(cvRound(dark.y), cvRound(dark.x)) + 100)
        << "angle " << a;
    // The detected edge's normal agrees with the drawn one.
    EXPECT_GT(n.x * std::cos(a) + n.y * std::sin(a), 0.99) << "angle " << a;
  }
}

// An edge turning through vertical and through horizontal, of either polarity, keeps a
// continuous theta (no jump to theta + pi) and a continuous rho.
TEST(Extractor, ThetaAndRhoAreContinuousAsAnEdgeTurnsThroughVerticalAndHorizontal) {
  Extractor ex(test::testIntrinsics());
  for (const double base : {0.0, kPi / 2.0, kPi, -kPi / 2.0}) {
    double prev_theta = 0.0;
    double prev_rho = 0.0;
    bool first = true;
    for (double da = -0.3; da <= 0.3; da += 0.03) {
      const Features f = ex.extract(halfPlane(base + da, 300.0, 260.0));
      const Segment& s = longest(f);
      if (!first) {
        EXPECT_LT(std::abs(s.theta - prev_theta), 0.1) << "base " << base << " step " << da;
        EXPECT_LT(std::abs(s.rho - prev_rho), 0.05) << "base " << base << " step " << da;
      }
      prev_theta = s.theta;
      prev_rho = s.rho;
      first = false;
    }
  }
}

TEST(Extractor, DescriptorsHaveOneRowPerSegmentAndAreDeterministic) {
  cv::Mat img(480, 640, CV_8U, cv::Scalar(60));
  cv::rectangle(img, cv::Rect(100, 80, 200, 150), cv::Scalar(190), cv::FILLED);
  cv::rectangle(img, cv::Rect(380, 200, 120, 220), cv::Scalar(140), cv::FILLED);
  for (auto kind : {DescriptorKind::FastLbd, DescriptorKind::OpenCvLbd}) {
    ExtractorOptions o;
    o.descriptor = kind;
    Extractor ex(test::testIntrinsics(), o);
    const Features a = ex.extract(img);
    const Features b = ex.extract(img);
    ASSERT_GE(a.size(), 8U);
    EXPECT_EQ(a.descriptors.rows, static_cast<int>(a.size()));
    EXPECT_EQ(a.descriptors.cols, kind == DescriptorKind::FastLbd ? 36 : 32);
    EXPECT_EQ(a.kind, kind);
    EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_HAMMING), 0.0);
    for (const Segment& s : a.segments) EXPECT_GE(s.length, o.min_length_px);
  }
}

TEST(Extractor, MaxLinesKeepsTheLongest) {
  cv::Mat img(480, 640, CV_8U, cv::Scalar(60));
  for (int k = 0; k < 8; ++k) cv::rectangle(img, cv::Rect(20 + 75 * k, 40, 40, 60 + 40 * k), cv::Scalar(200), cv::FILLED);
  ExtractorOptions o;
  o.max_lines = 5;
  Extractor ex(test::testIntrinsics(), o);
  const Features f = ex.extract(img);
  ASSERT_EQ(f.size(), 5U);
  for (std::size_t i = 1; i < f.size(); ++i) EXPECT_GE(f.segments[i - 1].length, f.segments[i].length);
  EXPECT_GT(f.segments.back().length, 250.0F);  // edges of 340, 340, 300, 300, 260 px
}

TEST(Extractor, RefusesImagesOfTheWrongSizeOrTypeNamingTheProblem) {
  Extractor ex(test::testIntrinsics());
  try {
    (void)ex.extract(cv::Mat(240, 320, CV_8U, cv::Scalar(0)));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("320x240"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("640x480"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)ex.extract(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0))), std::invalid_argument);
  core::Intrinsics bad = test::testIntrinsics();
  bad.fx = 0.0;
  EXPECT_THROW(Extractor{bad}, std::invalid_argument);
  ExtractorOptions o;
  o.min_length_px = 1.0F;
  EXPECT_THROW((Extractor{test::testIntrinsics(), o}), std::invalid_argument);
}

TEST(Extractor, DescriptorSmoothingChangesOnlyTheDescriptors) {
  cv::Mat img(480, 640, CV_8U, cv::Scalar(60));
  cv::rectangle(img, cv::Rect(100, 80, 200, 150), cv::Scalar(190), cv::FILLED);
  cv::rectangle(img, cv::Rect(380, 200, 120, 220), cv::Scalar(140), cv::FILLED);
  cv::randu(img(cv::Rect(100, 80, 200, 150)), 150, 230);  // texture the descriptors see
  ExtractorOptions raw;
  raw.describe_smoothing = 0.0;
  ExtractorOptions smooth;
  smooth.describe_smoothing = 3.0;
  Extractor a(test::testIntrinsics(), raw);
  Extractor b(test::testIntrinsics(), smooth);
  const Features fa = a.extract(img);
  const Features fb = b.extract(img);
  ASSERT_GE(fa.size(), 8U);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa.segments[i].a, fb.segments[i].a);
    EXPECT_EQ(fa.segments[i].b, fb.segments[i].b);
  }
  EXPECT_GT(cv::norm(fa.descriptors, fb.descriptors, cv::NORM_HAMMING), 0.0);
}

TEST(Extractor, SmoothingComesFromTheConfigAndOutOfRangeIsRefused) {
  const core::DaemonConfig c = core::parseConfig("features:\n  describe_smoothing_px: 1.5\n", "test.yaml");
  EXPECT_EQ(ExtractorOptions::fromConfig(c.features).describe_smoothing, 1.5);
  EXPECT_EQ(ExtractorOptions::fromConfig(core::FeaturesConfig{}).describe_smoothing,
            ExtractorOptions{}.describe_smoothing);
  try {
    (void)core::parseConfig("features:\n  describe_smoothing_px: -1\n", "test.yaml");
    FAIL() << "no exception";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("features.describe_smoothing_px"), std::string::npos) << e.what();
  }
  ExtractorOptions o;
  o.describe_smoothing = 11.0;
  try {
    Extractor ex(test::testIntrinsics(), o);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("describe_smoothing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace linenav::features
