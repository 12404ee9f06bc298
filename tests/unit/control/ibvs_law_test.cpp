// SPDX-License-Identifier: MIT
// IbvsLaw against values computed by hand, its signs, the +-epsilon rule, the median guard
// and the refusals (too few lines, degenerate, bad input).
#include "linenav/control/ibvs_law.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/tests/support/configs.hpp"
#include "paper_law.hpp"

namespace linenav::control {
namespace {

constexpr double pi = std::numbers::pi;

// Three lines, lambda = 0.5, h1 = 0.6, h2 = 0.4, epsilon = 1e-3.
//   I_a : (0.10, 0)  (0.20, pi/3)  (0.30, pi)   X = 0.10, 0.10, -0.30   X_a  = -0.1/3
//   I_N : (0.05, 0)  (0.10, pi/3)  (0.40, pi)   X = 0.05, 0.05, -0.40   X_N  = -0.1
//   I_NN: (0.00, 0)  (0.30, pi/3)  (0.15, pi)   X = 0.00, 0.15, -0.15   X_NN =  0
//   J_a terms cos^2 + rho^2 cos 2theta: 1 + 0.01 = 1.01; 0.25 - 0.04 / 2 = 0.23; 1 + 0.09 = 1.09
//   J_a = 2.33 / 3 = 0.776667
//   error = 0.6 (-1/30 + 1/10) + 0.4 (-1/30) = 0.04 - 0.013333 = 2/75
//   omega = -0.5 / (2.33/3 + 0.001) * 2/75 = -(1/75) / (2.333/3) = -1 / 58.325 = -0.0171453
TEST(IbvsLaw, MatchesAHandComputedThreeLineCase) {
  IbvsLaw law(paperLaw());
  const std::vector<ImageLine> a{{0.10, 0.0}, {0.20, pi / 3}, {0.30, pi}};
  const std::vector<ImageLine> N{{0.05, 0.0}, {0.10, pi / 3}, {0.40, pi}};
  const std::vector<ImageLine> NN{{0.00, 0.0}, {0.30, pi / 3}, {0.15, pi}};
  const IbvsResult r = law.compute(a, N, NN);
  EXPECT_EQ(r.status, IbvsStatus::ok);
  EXPECT_NEAR(r.X_a, -0.1 / 3.0, 1e-12);
  EXPECT_NEAR(r.X_N, -0.1, 1e-12);
  EXPECT_NEAR(r.X_NN, 0.0, 1e-12);
  EXPECT_NEAR(r.J_a, 2.33 / 3.0, 1e-12);
  EXPECT_NEAR(r.error, 2.0 / 75.0, 1e-12);
  EXPECT_NEAR(r.omega, -1.0 / 58.325, 1e-12);
  EXPECT_EQ(r.lines_matched, 3u);
  EXPECT_EQ(r.lines_used, 3u);
}

TEST(IbvsLaw, WithoutNNItIsEquation13) {
  IbvsLaw law(paperLaw());
  const std::vector<ImageLine> a{{0.10, 0.0}, {0.20, pi / 3}, {0.30, pi}};
  const std::vector<ImageLine> N{{0.05, 0.0}, {0.10, pi / 3}, {0.40, pi}};
  const IbvsResult r = law.compute(a, N, {});
  EXPECT_EQ(r.status, IbvsStatus::ok);
  // error = X_a - X_N = -1/30 + 1/10 = 1/15; omega = -0.5 / (2.333/3) / 15
  EXPECT_NEAR(r.error, 1.0 / 15.0, 1e-12);
  EXPECT_NEAR(r.omega, -0.5 * 3.0 / 2.333 / 15.0, 1e-12);
}

// Vertical lines further right in I_a than in I_N: the robot must turn right (omega < 0),
// which moves the scene left in the image. With the lines to the left, it turns left.
TEST(IbvsLaw, LinesShiftedRightTurnTheRobotRight) {
  IbvsLaw law(paperLaw());
  const std::vector<ImageLine> N{{-0.2, 0.0}, {0.0, 0.0}, {0.25, 0.05}};
  std::vector<ImageLine> right = N;
  std::vector<ImageLine> left = N;
  for (ImageLine& l : right) l.rho += 0.05;
  for (ImageLine& l : left) l.rho -= 0.05;
  const IbvsResult r = law.compute(right, N, N);
  const IbvsResult l = law.compute(left, N, N);
  ASSERT_EQ(r.status, IbvsStatus::ok);
  ASSERT_EQ(l.status, IbvsStatus::ok);
  EXPECT_GT(r.J_a, 1.0);
  EXPECT_LT(r.omega, -0.01);
  EXPECT_GT(l.omega, 0.01);
  // J_a = 1 + mean(rho^2) differs by 0.3 % between the two sets.
  EXPECT_NEAR(r.omega, -l.omega, 1e-2 * std::abs(r.omega));
}

// (rho, theta) and (-rho, theta + pi) are the same line; the law must not care which the
// line detector produced.
TEST(IbvsLaw, IndependentOfTheLineParameterization) {
  IbvsLaw law(paperLaw());
  const std::vector<ImageLine> a{{0.12, 0.1}, {-0.3, 0.4}, {0.2, 2.0}, {0.05, -1.2}};
  const std::vector<ImageLine> N{{0.10, 0.12}, {-0.33, 0.38}, {0.18, 1.9}, {0.02, -1.1}};
  std::vector<ImageLine> a_flipped = a;
  for (ImageLine& l : a_flipped) l = {-l.rho, l.theta + pi};
  const IbvsResult r1 = law.compute(a, N, N);
  const IbvsResult r2 = law.compute(a_flipped, N, N);
  EXPECT_NEAR(r1.omega, r2.omega, 1e-12);
  EXPECT_NEAR(r1.J_a, r2.J_a, 1e-12);
}

// Horizontal lines (theta = pi/2) have J_a terms -rho^2: four of them make J_a < 0, and the
// denominator must be J_a - epsilon, not J_a + epsilon.
TEST(IbvsLaw, EpsilonTakesTheSignOfJa) {
  IbvsParams p = paperLaw();
  p.j_a_min = 0.0;  // guard off, to see the raw law
  p.epsilon = 0.01;
  IbvsLaw law(p);
  const std::vector<ImageLine> a{{0.3, pi / 2 - 0.1}, {0.4, pi / 2 + 0.05}, {0.35, pi / 2}, {0.2, pi / 2 - 0.2}};
  const std::vector<ImageLine> N{{0.3, pi / 2}, {0.4, pi / 2}, {0.35, pi / 2 + 0.1}, {0.2, pi / 2}};
  const IbvsResult r = law.compute(a, N, N);
  ASSERT_EQ(r.status, IbvsStatus::ok);
  ASSERT_LT(r.J_a, 0.0);
  EXPECT_NEAR(r.omega, -p.lambda / (r.J_a - p.epsilon) * r.error, 1e-12);

  // J_a = 0 exactly: one line (0, 0) with term 1, and four theta = +-pi/2 lines with term
  // -0.25 each (cos(+-pi) is exactly -1); the denominator is +epsilon, omega stays finite.
  const std::vector<ImageLine> zero_a{{0.0, 0.0}, {0.5, pi / 2}, {0.5, -pi / 2}, {0.5, pi / 2}, {0.5, -pi / 2}};
  std::vector<ImageLine> zero_N = zero_a;
  zero_N[0].rho = -0.01;
  const IbvsResult z = law.compute(zero_a, zero_N, zero_N);
  ASSERT_EQ(z.J_a, 0.0);
  EXPECT_NEAR(z.omega, -p.lambda / (z.J_a + p.epsilon) * z.error, 1e-9);
  EXPECT_LT(z.omega, 0.0);
}

// Guard case (j_a_min = 0.5): three vertical lines agree on an error of about 0.025; two
// mismatched near-horizontal lines far out (rho = 0.8) have errors of +-0.16 and J_a terms
// of -0.617 each, dragging J_a over all five to 0.359. The median error is 0.025 and the
// max(3, ceil(5/2)) = 3 lines nearest it are the verticals (J_a = 1.0103), so the command must
// equal the law on those three alone.
TEST(IbvsLaw, GuardUsesTheLinesNearTheMedianErrorWhenJaIsSmall) {
  IbvsParams p = paperLaw();
  p.j_a_min = 0.5;
  IbvsLaw law(p);
  const std::vector<ImageLine> a{{0.10, 0.0}, {0.12, 0.0}, {0.08, 0.0}, {0.8, pi / 2 - 0.1}, {0.8, pi / 2 + 0.1}};
  const std::vector<ImageLine> N{{0.07, 0.0}, {0.10, 0.0}, {0.055, 0.0}, {0.8, pi / 2 + 0.1}, {0.8, pi / 2 - 0.1}};
  const std::vector<ImageLine> NN{{0.04, 0.0}, {0.07, 0.0}, {0.03, 0.0}, {0.8, pi / 2 + 0.1}, {0.8, pi / 2 - 0.1}};
  const IbvsResult r = law.compute(a, N, NN);
  EXPECT_EQ(r.status, IbvsStatus::guarded);
  EXPECT_NEAR(r.J_a_full, 0.35925, 1e-5);
  EXPECT_NEAR(r.J_a, (1.01 + 1.0144 + 1.0064) / 3.0, 1e-12);
  EXPECT_EQ(r.lines_used, 3u);
  EXPECT_EQ(r.lines_matched, 5u);

  const std::vector<ImageLine> a3(a.begin(), a.begin() + 3);
  const std::vector<ImageLine> N3(N.begin(), N.begin() + 3);
  const std::vector<ImageLine> NN3(NN.begin(), NN.begin() + 3);
  const IbvsResult expected = IbvsLaw(p).compute(a3, N3, NN3);
  ASSERT_EQ(expected.status, IbvsStatus::ok);
  EXPECT_NEAR(r.omega, expected.omega, 1e-15);
  EXPECT_NEAR(r.X_a, 0.1, 1e-12);
  EXPECT_NEAR(r.X_N, 0.075, 1e-12);
  EXPECT_LT(r.omega, 0.0);

  // With the default threshold (0.1) the same lines pass unguarded.
  const IbvsResult unguarded = IbvsLaw(paperLaw()).compute(a, N, NN);
  EXPECT_EQ(unguarded.status, IbvsStatus::ok);
  EXPECT_EQ(unguarded.lines_used, 5u);
}

// Only horizontal lines: J_a = -mean(rho^2) = -0.075 over all four, and |J_a| <= 0.0967 on
// any three of them; the heading is not observable and the caller must stop.
TEST(IbvsLaw, ReportsDegenerateWhenTheMedianSubsetIsSingularToo) {
  IbvsLaw law(paperLaw());
  const std::vector<ImageLine> a{{0.1, pi / 2}, {0.2, pi / 2}, {0.3, pi / 2}, {0.4, pi / 2}};
  const std::vector<ImageLine> N{{0.1, pi / 2 + 0.01}, {0.2, pi / 2}, {0.3, pi / 2 - 0.02}, {0.4, pi / 2}};
  const IbvsResult r = law.compute(a, N, N);
  EXPECT_EQ(r.status, IbvsStatus::degenerate);
  EXPECT_FALSE(r.usable());
  EXPECT_EQ(r.omega, 0.0);
  EXPECT_NEAR(r.J_a_full, -0.075, 1e-12);
}

// Three horizontal lines far out (term -rho^2 = -1 each) cancel three vertical ones whose
// error X_a - X_N is 0.03, and the far lines' error is 0.03 too (I_N sees them tilted by
// 0.03 rad); five horizontal lines near the centre have no error. J_a over all eleven is
// 0.0017, and the six lines nearest the median error (0.03) are the verticals and the far
// horizontals, J_a = 0.0051: singular as well. The fallback keeps the three verticals
// (cos^2 theta >= 0.5), and their law is the command.
TEST(IbvsLaw, FallsBackToNearVerticalLinesWhenTheMedianSubsetIsSingular) {
  IbvsLaw law(paperLaw());
  std::vector<ImageLine> a{{0.10, 0.0}, {0.12, 0.0}, {0.08, 0.0}, {1.0, pi / 2}, {1.0, pi / 2}, {1.0, pi / 2}};
  for (int i = 0; i < 5; ++i) a.push_back({0.05, pi / 2});
  std::vector<ImageLine> N = a;
  for (std::size_t i = 0; i < 3; ++i) N[i].rho -= 0.03;
  for (std::size_t i = 3; i < 6; ++i) N[i].theta += 0.03;
  const IbvsResult r = law.compute(a, N, N);
  ASSERT_EQ(r.status, IbvsStatus::guarded);
  EXPECT_NEAR(r.J_a_full, (3.0308 - 3.0 - 5 * 0.0025) / 11.0, 1e-9);
  EXPECT_EQ(r.lines_used, 3u);
  EXPECT_EQ(r.lines_matched, 11u);
  const std::vector<ImageLine> a3(a.begin(), a.begin() + 3);
  const std::vector<ImageLine> N3(N.begin(), N.begin() + 3);
  const IbvsResult expected = IbvsLaw(paperLaw()).compute(a3, N3, N3);
  ASSERT_EQ(expected.status, IbvsStatus::ok);
  EXPECT_NEAR(r.omega, expected.omega, 1e-15);
  EXPECT_NEAR(r.J_a, 3.0308 / 3.0, 1e-12);
  EXPECT_LT(r.omega, 0.0);  // the lines lie right of where I_N has them: turn right
}

TEST(IbvsLaw, RefusesTooFewLinesAndBadInput) {
  IbvsLaw law(paperLaw());
  const std::vector<ImageLine> two{{0.1, 0.0}, {0.2, 0.0}};
  const std::vector<ImageLine> three{{0.1, 0.0}, {0.2, 0.0}, {0.3, 0.0}};
  EXPECT_EQ(law.compute(two, two, two).status, IbvsStatus::too_few_lines);
  EXPECT_EQ(law.compute(three, two, three).status, IbvsStatus::invalid_input);
  EXPECT_EQ(law.compute(three, three, two).status, IbvsStatus::invalid_input);
  std::vector<ImageLine> bad = three;
  bad[1].theta = std::nan("");
  const IbvsResult r = law.compute(three, bad, three);
  EXPECT_EQ(r.status, IbvsStatus::invalid_input);
  EXPECT_EQ(r.omega, 0.0);
  EXPECT_FALSE(r.usable());
}

TEST(IbvsLaw, RejectsBadParametersNamingThem) {
  IbvsParams p = paperLaw();
  p.lambda = -0.4;
  try {
    IbvsLaw law(p);
    FAIL() << "accepted lambda = -0.4";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lambda"), std::string::npos) << e.what();
  }
  p = {};
  p.h1 = 0.7;  // h1 + h2 = 1.1
  EXPECT_THROW(IbvsLaw{p}, std::invalid_argument);
  p = {};
  p.epsilon = 0.0;
  EXPECT_THROW(IbvsLaw{p}, std::invalid_argument);
}

// The gains of the config's control section reach the law: the hand-computed case above
// with lambda 0.8, h1 0.3, h2 0.7 read from YAML, against eq. (14) worked out for them.
TEST(IbvsLaw, TheConfigsGainsAreTheOnesTheLawApplies) {
  const core::DaemonConfig c = core::parseConfig(
      "control: {lambda: 0.8, h1: 0.3, h2: 0.7, epsilon: 0.02, lateral_gain: 0, outlier_k: 0}\n", "t.yaml");
  IbvsLaw law(IbvsParams::fromConfig(c.control));
  const std::vector<ImageLine> a{{0.10, 0.0}, {0.20, pi / 3}, {0.30, pi}};
  const std::vector<ImageLine> N{{0.05, 0.0}, {0.10, pi / 3}, {0.40, pi}};
  const std::vector<ImageLine> NN{{0.00, 0.0}, {0.30, pi / 3}, {0.15, pi}};
  const IbvsResult r = law.compute(a, N, NN);
  ASSERT_EQ(r.status, IbvsStatus::ok);
  // X_a - X_N = 1/15, X_a - X_NN = -1/30: error = 0.3/15 - 0.7/30 = -1/300;
  // omega = -0.8 / (2.33/3 + 0.02) * (-1/300).
  EXPECT_NEAR(r.error, -1.0 / 300.0, 1e-12);
  EXPECT_NEAR(r.omega, 0.8 / (2.33 / 3.0 + 0.02) / 300.0, 1e-12);
}

// One set of defaults: a default-built law is the one the daemon runs with the shipped
// config (and with an empty one), so a test of IbvsLaw{} tests what the robot does.
TEST(IbvsLaw, DefaultsAreTheShippedConfigs) {
  const auto gains = [](const IbvsParams& p) {
    return std::tuple(p.lambda, p.h1, p.h2, p.epsilon, p.lateral_gain, p.outlier_k);
  };
  for (const core::DaemonConfig& c : test::shippedAndEmptyConfigs()) {
    EXPECT_EQ(gains(IbvsParams{}), gains(IbvsParams::fromConfig(c.control)));
  }
}

}  // namespace
}  // namespace linenav::control
