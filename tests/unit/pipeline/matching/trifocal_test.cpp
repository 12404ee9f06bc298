// SPDX-License-Identifier: MIT
// Trifocal tensor from lines against synthetic ground truth: random 3D segments seen by three
// random cameras (normalized coordinates; 1 px = 1/500 for a 500 px focal length).
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "linenav/pipeline/matching/trifocal.hpp"
#include "synthetic_lines.hpp"

namespace linenav::matching {
namespace {

constexpr double kFocalPx = 500.0;
constexpr double kPx = 1.0 / kFocalPx;
constexpr double kDeg = std::numbers::pi / 180.0;
// 4 px: the median transfer error of true triplets stays below 2 px at 0.5 px endpoint noise.
constexpr double kThresholdPx = 4.0;
constexpr double kThreshold = kThresholdPx * kPx;

std::vector<LineTriplet> linesOf(const std::vector<testing::TripletTruth>& t) {
  std::vector<LineTriplet> out;
  for (const auto& x : t) out.push_back(x.line);
  return out;
}

// Makes a triplet wrong: its view-3 segment becomes another one.
void takeView3(LineTriplet& t, const LineTriplet& from) {
  t.l3 = from.l3;
  t.a3 = from.a3;
  t.b3 = from.b3;
}

double worstRelationResidual(const TrifocalTensor& T, const std::vector<LineTriplet>& lines) {
  double worst = 0.0;
  for (const auto& l : lines) worst = std::max(worst, T.relationResidual(l.l1, l.l2, l.l3));
  return worst;
}

TEST(TrifocalFromLines, NoiselessTensorSatisfiesRelation1OnUsedAndFreshLines) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(seed);
    const auto cams = testing::randomCameras(rng, 10.0 * kDeg, 0.5);
    const auto used = linesOf(testing::visibleTriplets(rng, cams, 40, 0.0, testing::randomSegment));
    const auto fresh = linesOf(testing::visibleTriplets(rng, cams, 40, 0.0, testing::randomSegment));
    ASSERT_EQ(used.size(), 40U);
    const auto T = trifocalFromLines(used);
    ASSERT_TRUE(T.has_value()) << "seed " << seed;
    EXPECT_LT(worstRelationResidual(*T, used), 1e-9) << "seed " << seed;
    EXPECT_LT(worstRelationResidual(*T, fresh), 1e-9) << "seed " << seed;
  }
}

TEST(TrifocalFromLines, ThirteenNoiselessLinesDetermineTheTensor) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 rng(100 + seed);
    const auto cams = testing::randomCameras(rng, 10.0 * kDeg, 0.5);
    const auto used = linesOf(testing::visibleTriplets(rng, cams, 13, 0.0, testing::randomSegment));
    const auto fresh = linesOf(testing::visibleTriplets(rng, cams, 40, 0.0, testing::randomSegment));
    const auto T = trifocalFromLines(used);
    ASSERT_TRUE(T.has_value()) << "seed " << seed;
    EXPECT_LT(worstRelationResidual(*T, fresh), 1e-9) << "seed " << seed;
  }
}

TEST(TrifocalFromLines, TwelveLinesAreRefusedAsTooFew) {
  std::mt19937_64 rng(7);
  const auto cams = testing::randomCameras(rng, 10.0 * kDeg, 0.5);
  const auto lines = linesOf(testing::visibleTriplets(rng, cams, 12, 0.0, testing::randomSegment));
  ASSERT_EQ(lines.size(), 12U);
  EXPECT_FALSE(trifocalFromLines(lines).has_value());
  EXPECT_FALSE(ransacTrifocal(lines).has_value());
}

TEST(TrifocalFromLines, LinesAtInfinityAreRefused) {
  std::mt19937_64 rng(8);
  const auto cams = testing::randomCameras(rng, 10.0 * kDeg, 0.5);
  auto lines = linesOf(testing::visibleTriplets(rng, cams, 20, 0.0, testing::randomSegment));
  lines[3].l2 = Eigen::Vector3d(0.0, 0.0, 1.0);
  EXPECT_FALSE(trifocalFromLines(lines).has_value());
}

// Segments whose images are all near-horizontal, l ~ (0, +-1, c), as the many horizontal
// edges of a corridor: directions within a few degrees of the camera's x axis in height and
// up to ~30 degrees in depth. (Segments that are all exactly horizontal in 3D all meet the
// line at infinity of the horizontal plane, a configuration that does not determine the
// tensor; that case is checked to be refused below.)
testing::Segment3 imageHorizontalSegment(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(2.0, 10.0);
  std::uniform_real_distribution<double> len(0.5, 3.0);
  const double z = depth(rng);
  const Eigen::Vector3d c(u(rng) * 0.3 * z, u(rng) * 0.25 * z, z);
  const Eigen::Vector3d d = Eigen::Vector3d(1.0, 0.12 * u(rng), 0.6 * u(rng)).normalized();
  const double h = 0.5 * len(rng);
  return {c - h * d, c + h * d};
}

testing::Segment3 horizontal3dSegment(std::mt19937_64& rng) {
  testing::Segment3 s = imageHorizontalSegment(rng);
  s.B.y() = s.A.y();
  return s;
}

std::array<testing::Camera, 3> robotCameras() {
  // A robot-like motion: yaw and forward/lateral translation, a little pitch and roll.
  std::array<testing::Camera, 3> cams;
  for (int k = 1; k < 3; ++k) {
    cams[k].R = testing::rotationXYZ(0.5 * kDeg * k, 5.0 * kDeg * k, 0.3 * kDeg * k);
    cams[k].t = Eigen::Vector3d(0.1 * k, 0.02 * k, -0.3 * k);
  }
  return cams;
}

TEST(TrifocalFromLines, LinesAllParallelToOnePlaneAreRefusedAsDegenerate) {
  std::mt19937_64 rng(300);
  const auto lines = linesOf(testing::visibleTriplets(rng, robotCameras(), 40, 0.0, horizontal3dSegment));
  ASSERT_EQ(lines.size(), 40U);
  EXPECT_FALSE(trifocalFromLines(lines).has_value());
}

TEST(TrifocalFromLines, SceneOfOnlyHorizontalLinesStillWorks) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(200 + seed);
    const auto cams = robotCameras();
    const auto used = linesOf(testing::visibleTriplets(rng, cams, 40, 0.0, imageHorizontalSegment));
    const auto fresh = linesOf(testing::visibleTriplets(rng, cams, 40, 0.0, imageHorizontalSegment));
    for (const auto& l : used) {
      for (const Eigen::Vector3d* x : {&l.l1, &l.l2, &l.l3}) {
        ASSERT_LT(std::abs(x->x()), std::sin(25.0 * kDeg)) << "scene has a line far from horizontal: " << x->transpose();
      }
    }
    const auto T = trifocalFromLines(used);
    ASSERT_TRUE(T.has_value()) << "seed " << seed;
    EXPECT_LT(worstRelationResidual(*T, fresh), 1e-9) << "seed " << seed;

  }
}

struct Outcome {
  int inliers = 0, kept = 0, outliers = 0, rejected = 0;
};

using SegmentMaker = testing::Segment3 (*)(std::mt19937_64&);

// 100 triplets with 0.5 px endpoint noise, 30 of them outliers, through RANSAC.
Outcome runWithOutliers(std::uint64_t seed, std::vector<LineTriplet>* lines_out = nullptr,
                        std::optional<RansacResult>* result_out = nullptr,
                        SegmentMaker make = testing::randomSegment, bool robot_motion = false) {
  std::mt19937_64 rng(seed);
  const auto cams = robot_motion ? robotCameras() : testing::randomCameras(rng, 5.0 * kDeg, 0.3);
  constexpr int kTotal = 100;
  constexpr int kOutliers = 30;
  auto lines = linesOf(testing::visibleTriplets(rng, cams, kTotal, 0.5 * kPx, make));
  // Outliers: the view-3 segment of a true triplet replaced by an unrelated segment's, one that
  // the true geometry does not explain (transfer error above 3x the threshold; a replacement
  // that happens to fit is no outlier any method could detect).
  const auto truth = trifocalFromLines(linesOf(testing::visibleTriplets(rng, cams, 40, 0.0, make)));
  EXPECT_TRUE(truth.has_value());
  std::vector<std::uint8_t> is_outlier(kTotal, 0);
  const auto others = testing::visibleTriplets(rng, cams, 8 * kOutliers, 0.5 * kPx, make);
  std::size_t next = 0;
  for (int k = 0; k < kOutliers; ++k) {
    const auto i = static_cast<std::size_t>((k * 7) % kTotal);  // spread over the list; 7 and 100 are coprime
    LineTriplet wrong = lines[i];
    do {
      wrong = lines[i];
      takeView3(wrong, others.at(next++).line);
    } while (transferError(*truth, wrong) < 3.0 * kThreshold);
    lines[i] = wrong;
    is_outlier[i] = 1;
  }
  const auto r = ransacTrifocal(lines, {.threshold_px = kThresholdPx, .focal_px = kFocalPx, .seed = seed});
  Outcome o;
  if (!r) return o;
  for (int i = 0; i < kTotal; ++i) {
    if (is_outlier[static_cast<std::size_t>(i)]) {
      ++o.outliers;
      if (!r->inliers[static_cast<std::size_t>(i)]) ++o.rejected;
    } else {
      ++o.inliers;
      if (r->inliers[static_cast<std::size_t>(i)]) ++o.kept;
    }
  }
  if (lines_out) *lines_out = lines;
  if (result_out) *result_out = r;
  return o;
}

TEST(RansacTrifocal, ThirtyPercentOutliersHalfPixelNoiseKeepsInliersAndRejectsOutliers) {
  Outcome total;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Outcome o = runWithOutliers(seed);
    ASSERT_EQ(o.inliers + o.outliers, 100) << "RANSAC failed for seed " << seed;
    total.inliers += o.inliers;
    total.kept += o.kept;
    total.outliers += o.outliers;
    total.rejected += o.rejected;
    EXPECT_GE(o.kept, 0.80 * o.inliers) << "seed " << seed;  // per seed: a floor; the target is the total
    EXPECT_GE(o.rejected, 0.85 * o.outliers) << "seed " << seed;
  }
  std::printf("kept %d/%d true inliers, rejected %d/%d outliers\n", total.kept, total.inliers, total.rejected,
              total.outliers);
  EXPECT_GE(total.kept, 0.95 * total.inliers);
  EXPECT_GE(total.rejected, 0.95 * total.outliers);
}

TEST(RansacTrifocal, SceneOfOnlyHorizontalImageLinesWithOutliers) {
  Outcome total;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Outcome o = runWithOutliers(400 + seed, nullptr, nullptr, imageHorizontalSegment, true);
    ASSERT_EQ(o.inliers + o.outliers, 100) << "RANSAC failed for seed " << seed;
    total.inliers += o.inliers;
    total.kept += o.kept;
    total.outliers += o.outliers;
    total.rejected += o.rejected;
  }
  std::printf("horizontal scene: kept %d/%d true inliers, rejected %d/%d outliers\n", total.kept, total.inliers,
              total.rejected, total.outliers);
  // Near-horizontal lines are close to the degenerate all-parallel-to-a-plane case, so the
  // tensor is less well determined than in a general scene: measured 93% kept, 91% rejected.
  EXPECT_GE(total.kept, 0.90 * total.inliers);
  EXPECT_GE(total.rejected, 0.88 * total.outliers);
}

TEST(RansacTrifocal, ReportsInlierRatioAndIsDeterministicForASeed) {
  std::vector<LineTriplet> lines;
  std::optional<RansacResult> first;
  runWithOutliers(3, &lines, &first);
  ASSERT_TRUE(first.has_value());
  EXPECT_NEAR(first->inlier_ratio, static_cast<double>(first->inlier_count) / static_cast<double>(lines.size()), 1e-12);
  EXPECT_NEAR(first->inlier_ratio, 0.7, 0.05);
  const auto again = ransacTrifocal(lines, {.threshold_px = kThresholdPx, .focal_px = kFocalPx, .seed = 3});
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->inliers, first->inliers);
  EXPECT_EQ(again->iterations, first->iterations);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(again->tensor.T[i], first->tensor.T[i]);
}

TEST(RansacTrifocal, AdaptiveIterationCountStopsEarlyWithoutOutliers) {
  std::mt19937_64 rng(11);
  const auto cams = testing::randomCameras(rng, 5.0 * kDeg, 0.3);
  const auto lines = linesOf(testing::visibleTriplets(rng, cams, 80, 0.5 * kPx, testing::randomSegment));
  const auto r = ransacTrifocal(lines, {.threshold_px = kThresholdPx, .focal_px = kFocalPx, .seed = 1});
  ASSERT_TRUE(r.has_value());
  EXPECT_GE(r->inlier_ratio, 0.95);
  EXPECT_LT(r->iterations, 100);
}

}  // namespace
}  // namespace linenav::matching
