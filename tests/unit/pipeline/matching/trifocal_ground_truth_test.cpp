// SPDX-License-Identifier: MIT
// ransacTrifocal against the exact tensor of the cameras (issue 19, point 6): random cameras,
// 100 line triplets of which 30 are wrong, endpoint noise of sigma 0.25, 0.5 and 1 px, for a
// 640x480 image at a focal length of 500 px and of 210 px (a wide-angle camera such as the
// real hallway's), with the inlier threshold given in pixels (2 px) and converted with the focal
// length. The figure of merit is relative to the data: the true tensor itself rejects true
// triplets whose noise pushes their transfer error over the threshold, so the recall is counted
// against the true tensor's.
//
// The issue asks for >= 95% of the true tensor's recall and >= 95% rejection of the wrong
// triplets. Neither refinement reaches it at every sigma yet. Measured over these ten scenes
// (% of the truth's recall, linear -> final refinement (the default) -> the 8 best candidates
// refined (RansacOptions::local_optimization); % of wrong triplets rejected by the last),
// f 500: sigma 0.25 88 -> 93 -> 95 / 97, sigma 0.5 69 -> 84 -> 89 / 96, sigma 1 57 -> 66 -> 76
// / 96; f 210: 86 -> 94 -> 98 / 98, 70 -> 88 -> 92 / 98, 54 -> 71 -> 76 / 95. Refined from the
// true tensor the same cost accepts 100-110% of what the truth does, so the shortfall is
// RANSAC's: in some scenes (seed 4007 at every sigma) no 13-line sample among the 2000 gives a
// hypothesis inside the true tensor's basin. The bounds below are what the refinements hold
// today (the default's measured figures less 3 points; the candidates' at least the default's
// less one point) and that they gain on the linear estimate; they fail on a regression, and the
// 95% target stays open.
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include "linenav/pipeline/matching/trifocal.hpp"
#include "synthetic_lines.hpp"

namespace linenav::matching {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kTriplets = 100;
constexpr int kWrong = 30;
constexpr int kSeeds = 10;
constexpr double kThresholdPx = 2.0;

struct Figures {
  int true_triplets = 0;
  int accepted_by_truth = 0;     // true triplets within the threshold of the exact tensor
  int accepted_by_estimate = 0;  // true triplets among ransacTrifocal's inliers
  int wrong = 0;
  int rejected = 0;  // wrong triplets ransacTrifocal left out
  int failures = 0;  // calls that returned no tensor

  [[nodiscard]] double recallOfTruth() const {
    return accepted_by_truth > 0 ? static_cast<double>(accepted_by_estimate) / accepted_by_truth : 0.0;
  }
  [[nodiscard]] double rejection() const { return wrong > 0 ? static_cast<double>(rejected) / wrong : 0.0; }
};

// Segments of random direction and 0.5-3 m long, centred 2-10 m ahead within the view.
struct SegmentsIn {
  testing::ViewBox box;
  testing::Segment3 operator()(std::mt19937_64& rng) const {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::uniform_real_distribution<double> depth(2.0, 10.0);
    std::uniform_real_distribution<double> len(0.5, 3.0);
    const double z = depth(rng);
    const Eigen::Vector3d c(u(rng) * 0.6 * box.half_width * z, u(rng) * 0.6 * box.half_height * z, z);
    const Eigen::Vector3d d = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const double h = 0.5 * len(rng);
    return {c - h * d, c + h * d};
  }
};

// One scene: 100 triplets, 30 made wrong by giving them another segment's view 3, chosen so
// that the exact tensor does not explain it (transfer error above 3 thresholds: a wrong
// triplet that the true geometry fits is no outlier any estimate could reject).
// How ransacTrifocal runs: linear refits only, the final geometric refinement only, or with
// the geometric local optimization inside the loop (the default).
enum class Mode { linear, final_refine, local };
const char* name(Mode m) {
  return m == Mode::linear ? "linear" : m == Mode::final_refine ? "final-LM" : "LO-LM";
}

void runScene(std::uint64_t seed, double focal_px, double sigma_px, Mode mode, Figures& f) {
  std::mt19937_64 rng(seed);
  const auto cams = testing::randomCameras(rng, 5.0 * kDeg, 0.3);
  const TrifocalTensor truth = testing::trueTensor(cams);
  const testing::ViewBox box{320.0 / focal_px, 240.0 / focal_px, 25.0 / focal_px};
  const SegmentsIn make{box};
  const double noise = sigma_px / focal_px;
  const double threshold = kThresholdPx / focal_px;
  auto truths = testing::visibleTriplets(rng, cams, kTriplets, noise, make, box);
  ASSERT_EQ(truths.size(), static_cast<std::size_t>(kTriplets));
  std::vector<LineTriplet> lines;
  for (const auto& t : truths) lines.push_back(t.line);
  const auto others = testing::visibleTriplets(rng, cams, 20 * kWrong, noise, make, box);
  std::vector<std::uint8_t> wrong(kTriplets, 0);
  std::size_t next = 0;
  for (int k = 0; k < kWrong; ++k) {
    const auto i = static_cast<std::size_t>((k * 7) % kTriplets);  // spread out; 7 and 100 are coprime
    LineTriplet w = lines[i];
    do {
      w = lines[i];
      ASSERT_LT(next, others.size());
      const LineTriplet& o = others[next++].line;
      w.l3 = o.l3;
      w.a3 = o.a3;
      w.b3 = o.b3;
    } while (transferError(truth, w) < 3.0 * threshold);
    lines[i] = w;
    wrong[i] = 1;
  }
  RansacOptions options;
  options.threshold_px = kThresholdPx;
  options.focal_px = focal_px;
  options.seed = seed;
  options.refine = mode != Mode::linear;
  options.local_optimization = mode == Mode::local;
  const auto r = ransacTrifocal(lines, options);
  if (!r) ++f.failures;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const bool in = r && r->inliers[i] != 0;
    if (wrong[i]) {
      ++f.wrong;
      f.rejected += in ? 0 : 1;
    } else {
      ++f.true_triplets;
      f.accepted_by_truth += transferError(truth, lines[i]) < threshold ? 1 : 0;
      f.accepted_by_estimate += in ? 1 : 0;
    }
  }
}

Figures run(double focal_px, double sigma_px, Mode mode) {
  Figures f;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) runScene(1000 * seed + 7, focal_px, sigma_px, mode, f);
  std::printf(
      "f %3.0f px, sigma %.2f px, %-9s: true tensor accepts %5.1f%% of the true triplets, the estimate %5.1f%% "
      "(%5.1f%% of the true tensor's); wrong triplets rejected %5.1f%%; no tensor %d of %d\n",
      focal_px, sigma_px, name(mode), 100.0 * f.accepted_by_truth / f.true_triplets,
      100.0 * f.accepted_by_estimate / f.true_triplets, 100.0 * f.recallOfTruth(), 100.0 * f.rejection(), f.failures,
      kSeeds);
  return f;
}

TEST(TrifocalGroundTruth, ExactTensorOfTheCamerasSatisfiesRelation1) {
  std::mt19937_64 rng(5);
  const auto cams = testing::randomCameras(rng, 5.0 * kDeg, 0.3);
  const TrifocalTensor T = testing::trueTensor(cams);
  const auto lines = testing::visibleTriplets(rng, cams, 50, 0.0, testing::randomSegment);
  for (const auto& t : lines) {
    EXPECT_LT(T.relationResidual(t.line.l1, t.line.l2, t.line.l3), 1e-12);
    EXPECT_LT(transferError(T, t.line), 1e-12);
  }
}

// Bounds of the refined estimate for one focal length and sigma (see the file comment).
struct Case {
  double focal_px;
  double sigma_px;
  double min_recall_of_truth;  // the refined estimate's, measured less 3 points
  double min_rejection;
  double min_gain;  // of the refined recall over the linear one
};

class TrifocalNoise : public ::testing::TestWithParam<Case> {};

TEST_P(TrifocalNoise, RefinedEstimateKeepsItsRecallAndRejectionAndGainsOnTheLinearOne) {
  const Case c = GetParam();
  const Figures linear = run(c.focal_px, c.sigma_px, Mode::linear);
  const Figures final_only = run(c.focal_px, c.sigma_px, Mode::final_refine);
  const Figures f = run(c.focal_px, c.sigma_px, Mode::local);
  EXPECT_EQ(final_only.failures, 0);
  EXPECT_EQ(f.failures, 0);
  EXPECT_GE(final_only.recallOfTruth(), c.min_recall_of_truth);
  EXPECT_GE(final_only.rejection(), c.min_rejection);
  EXPECT_GE(final_only.recallOfTruth() - linear.recallOfTruth(), c.min_gain);
  EXPECT_GE(f.recallOfTruth(), final_only.recallOfTruth() - 0.01);
  EXPECT_GE(f.rejection(), 0.94);
  ::testing::Test::RecordProperty("linear_recall_of_truth", std::to_string(linear.recallOfTruth()));
  ::testing::Test::RecordProperty("final_refine_recall_of_truth", std::to_string(final_only.recallOfTruth()));
  ::testing::Test::RecordProperty("recall_of_truth", std::to_string(f.recallOfTruth()));
  ::testing::Test::RecordProperty("rejection", std::to_string(f.rejection()));
}

INSTANTIATE_TEST_SUITE_P(FocalAndSigma, TrifocalNoise,
                         ::testing::Values(Case{500.0, 0.25, 0.90, 0.94, 0.02}, Case{500.0, 0.5, 0.81, 0.92, 0.08},
                                           Case{500.0, 1.0, 0.63, 0.89, 0.08}, Case{210.0, 0.25, 0.91, 0.95, 0.02},
                                           Case{210.0, 0.5, 0.85, 0.95, 0.08}, Case{210.0, 1.0, 0.67, 0.92, 0.08}),
                         [](const ::testing::TestParamInfo<Case>& p) {
                           const int f = static_cast<int>(p.param.focal_px);
                           const int s = static_cast<int>(p.param.sigma_px * 100.0);
                           return "f" + std::to_string(f) + "_sigma" + std::to_string(s) + "cpx";
                         });

}  // namespace
}  // namespace linenav::matching
