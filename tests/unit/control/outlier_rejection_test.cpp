// SPDX-License-Identifier: MIT
// IbvsLaw's rejection of lines inconsistent with the majority (outlier_k, ibvs_law.hpp) on
// hand-built vertical lines (theta = 0: X = rho, J_i = 1 + rho^2): six lines of a pure
// rotation psi = 0.02 (e_i = psi J_i) and one line whose error says the opposite, as the
// edge of a moved cabinet did in the simulated room.
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "linenav/control/ibvs_law.hpp"
#include "paper_law.hpp"

namespace linenav::control {
namespace {

constexpr double kPsi = 0.02;
const std::vector<double> kRho{0.0, 0.1, -0.1, 0.2, -0.2, 0.3};

struct Lines {
  std::vector<ImageLine> a;
  std::vector<ImageLine> N;
};

// The six consistent lines, then `extra` lines at rho 0.05 with error extra_error each.
Lines rotation(int extra, double extra_error) {
  Lines l;
  for (double rho : kRho) {
    l.a.push_back({rho, 0.0});
    l.N.push_back({rho - kPsi * (1.0 + rho * rho), 0.0});
  }
  for (int i = 0; i < extra; ++i) {
    l.a.push_back({0.05, 0.0});
    l.N.push_back({0.05 - extra_error, 0.0});
  }
  return l;
}

IbvsParams params(double k) {
  IbvsParams p = paperLaw();
  p.outlier_k = k;
  return p;
}

TEST(OutlierRejection, AContradictingLineIsLeftOutAndTheTurnKeepsItsSign) {
  const Lines l = rotation(1, -0.3);
  // Over the six kept lines (eq. 13): X_a - X_N = psi mean(J), J_a = mean(J) = 1 + 0.19 / 6.
  const double J = 1.0 + 0.19 / 6.0;
  const double expected = -0.5 / (J + 1e-3) * kPsi * J;
  IbvsLaw robust(params(3.0));
  const IbvsResult r = robust.compute(l.a, l.N, {});
  ASSERT_EQ(r.status, IbvsStatus::ok);
  EXPECT_EQ(r.lines_matched, 7u);
  EXPECT_EQ(r.lines_rejected, 1u);
  EXPECT_EQ(r.lines_used, 6u);
  EXPECT_NEAR(r.J_a, J, 1e-12);
  EXPECT_NEAR(r.error, kPsi * J, 1e-12);
  EXPECT_NEAR(r.omega, expected, 1e-12);
  EXPECT_LT(r.omega, 0.0);

  // The paper's law over all seven lines: the one line flips the sign of omega.
  IbvsLaw paper(params(0.0));
  const IbvsResult p = paper.compute(l.a, l.N, {});
  ASSERT_EQ(p.status, IbvsStatus::ok);
  EXPECT_EQ(p.lines_rejected, 0u);
  EXPECT_EQ(p.lines_used, 7u);
  const double sum_e = kPsi * (6.0 + 0.19) - 0.3;
  const double J7 = (6.0 + 0.19 + 1.0025) / 7.0;
  EXPECT_NEAR(p.omega, -0.5 / (J7 + 1e-3) * sum_e / 7.0, 1e-12);
  EXPECT_GT(p.omega, 0.0);
}

TEST(OutlierRejection, AConsistentSetKeepsEveryLine) {
  const Lines l = rotation(0, 0.0);
  IbvsLaw robust(params(3.0));
  IbvsLaw paper(params(0.0));
  const IbvsResult r = robust.compute(l.a, l.N, {});
  const IbvsResult p = paper.compute(l.a, l.N, {});
  EXPECT_EQ(r.lines_rejected, 0u);
  EXPECT_EQ(r.lines_used, 6u);
  EXPECT_DOUBLE_EQ(r.omega, p.omega);
}

TEST(OutlierRejection, FewerThanTwiceMinLinesAreUsedAsTheyAre) {
  Lines l = rotation(1, -0.3);
  l.a.erase(l.a.begin(), l.a.begin() + 2);  // 5 lines, fewer than 2 min_lines = 6
  l.N.erase(l.N.begin(), l.N.begin() + 2);
  IbvsLaw robust(params(3.0));
  IbvsLaw paper(params(0.0));
  const IbvsResult r = robust.compute(l.a, l.N, {});
  EXPECT_EQ(r.lines_rejected, 0u);
  EXPECT_EQ(r.lines_used, 5u);
  EXPECT_DOUBLE_EQ(r.omega, paper.compute(l.a, l.N, {}).omega);
}

TEST(OutlierRejection, AMajorityOfMovedLinesWins) {
  // Four lines of another motion against three of the rotation: the majority is what the
  // law follows, so the rejection is no help when most matched lines moved.
  Lines l;
  for (int i = 0; i < 3; ++i) {
    const double rho = 0.1 * i;
    l.a.push_back({rho, 0.0});
    l.N.push_back({rho - kPsi * (1.0 + rho * rho), 0.0});
  }
  for (int i = 0; i < 4; ++i) {
    const double rho = -0.1 * (i + 1);
    l.a.push_back({rho, 0.0});
    l.N.push_back({rho + 0.1 * (1.0 + rho * rho), 0.0});
  }
  IbvsLaw robust(params(3.0));
  const IbvsResult r = robust.compute(l.a, l.N, {});
  EXPECT_EQ(r.lines_rejected, 3u);
  EXPECT_GT(r.omega, 0.0);
}

TEST(OutlierRejection, NegativeOrNonFiniteParametersAreRefused) {
  EXPECT_THROW(IbvsLaw(params(-1.0)), std::invalid_argument);
  IbvsParams p = paperLaw();
  p.outlier_floor = 0.0;
  EXPECT_THROW((IbvsLaw(p)), std::invalid_argument);
}

}  // namespace
}  // namespace linenav::control
