// SPDX-License-Identifier: MIT
// The rotational velocity of the robot from lines matched in I_a, I_N and I_NN (eq. 9-14).
//
//   X_a = mean(rho_ai cos theta_ai), X_N, X_NN alike                      eq. (9)
//   J_a = mean(cos^2 theta_ai + rho_ai^2 cos 2 theta_ai)                   eq. (12)
//   omega = -lambda / (J_a +- epsilon) (h1 (X_a - X_N) + h2 (X_a - X_NN))  eq. (14)
//
// +-epsilon takes the sign of J_a (+ for J_a = 0), so the denominator moves away from zero.
// See line_interaction.hpp for the sign of the rho^2 term of J_a and for the conventions:
// omega > 0 turns the robot left; lines further right in I_a than in I_N (X_a > X_N, J_a > 0)
// give omega < 0, a right turn, which moves them left in the image towards I_N.
//
// Near-singular J_a (the paper's Discussion): when |J_a| < j_a_min, the law is recomputed on
// the lines whose error e_i = X_ai - X_Ni is nearest the median error: the
// max(min_lines, ceil(n/2)) lines with the smallest |e_i - median(e)| (ties broken by index).
// Mismatched lines have errors far from the consensus, and they are what usually drags J_a
// to zero. If that subset still has |J_a| < j_a_min, or is not smaller than the full set,
// the law falls back to the lines within 45 deg of vertical (cos^2 theta_ai >= 0.5): each of
// their J_a terms is cos^2 theta + rho^2 cos 2 theta >= 0.5, so their J_a cannot vanish, and
// near-horizontal lines are what drags J_a to zero (their term is about -rho^2, their X
// about 0: they dilute the feature without carrying the heading). Measured in the simulated
// room: J_a = 0.005 over 51 lines facing a shelf, the median subset as small, and a robot
// stopped for good in front of an unchanging view. Only when fewer than min_lines such lines
// exist is the result `degenerate` with omega = 0, and the caller must stop the robot.
//
// Rejection of lines inconsistent with the majority (an option beyond the paper; outlier_k
// = 0 is eq. (14) over every matched line). Eq. (14) is a ratio estimate of the rotation
// between I_a and I_N: each line's error e_i = h1 (X_ai - X_Ni) + h2 (X_ai - X_NNi) is about
// J_i psi for a rotation psi, with J_i the line's term of eq. (12). A line whose 3D line moved
// between teach and repeat (furniture moved, a person) or that was mismatched gives an error
// unrelated to psi, and a few of them decide the sign of omega when they carry the largest
// errors. Measured in the simulated room with the cabinet moved 0.4 m: in the second turn the
// cabinet's edge (e = +0.03, J = 1.22) against the static vertical lines (e = -0.09..-0.15,
// J = 0.7-1.1) made the robot turn right while the path turns left. So, when at least
// 2 min_lines lines are matched: psi = median(e_i / J_i) over the lines with J_i >= 0.5 (near
// vertical lines, whose ratio is well defined; at least min_lines of them), the residuals
// r_i = |e_i - J_i psi| of every line, their robust scale s = max(1.4826 median(r_i),
// outlier_floor), and the law is computed over the lines with r_i <= outlier_k s (if at
// least min_lines remain; otherwise over all). The guard below then works on those lines.
//
// Lateral term (an option beyond the paper; lateral_gain = 0 is eq. (14) exactly). The
// centroid abscissa X hardly sees a lateral offset y from the taught path: for a vertical
// line dX/dy = -1/Z, for lines along the path (floor-wall edges, rails, tile joints) it is 0
// at zero heading error, while dX/dpsi is about 1 for every line. Measured on the taught
// path of the simulated corridor (linenav demo --probe): d error / dy = 0.003-0.008 per m on
// the first 8 m against d error / dpsi = 0.23-0.29 per rad, so a lateral offset is
// corrected over a decay length of a / b = 30-80 m, and any small bias or start offset
// stays. The orientation theta of a line along the path does see it: with the line at
// height h below the camera (y down), eq. (8) gives d theta / d v_x = cos^2 theta / h
// (plane y = h), and forward motion leaves such a line's image unchanged (the plane through
// it and the camera centre does not move), and so does a heading change to first order
// (the rotation term of L_theta is -rho S_theta, and these lines pass near the principal
// point, rho ~ 0). So, over the lines whose I_N image is such a line - |rho_N| <= 0.15,
// 0.05 <= cos^2 theta_N <= 0.95 (neither vertical nor horizontal in the image), their
// segment's midpoint |y| >= 0.03 away from the horizon row y = 0 (the camera's optical axis
// is horizontal, as eq. (12) assumes too), |theta_a - theta_N| <= 0.35 rad (not a
// mismatch) - the lateral error is
//   e_lat = -median_i( sign(y_mid_Ni) (theta_ai - theta_Ni) )    (> 0: I_a left of I_N)
// with the difference of the orientations taken modulo pi (the same line either way round)
// and omega gets -lateral_gain * e_lat added when at least min_lines such lines exist.
// e_lat is in radians of line tilt (cos^2 theta / |h| per metre of offset, about
// 0.4-1.5 rad/m for floor lines 0.5 m below the camera); lateral_gain is in 1/s.
//
// compute() allocates nothing for up to max_lines lines (scratch reserved at construction).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "linenav/control/line_interaction.hpp"
#include "linenav/core/config.hpp"

namespace linenav::control {

// The defaults are the shipped config's (conf/linenavd.yaml, core::ControlConfig). The
// paper's eq. (14) exactly: lateral_gain 0, outlier_k 0, h1 + h2 = 1 of one's choice.
struct IbvsParams {
  double lambda = 1.5;    // gain, > 0
  double h1 = 1.0;        // weight of X_a - X_N
  double h2 = 0.0;        // weight of X_a - X_NN; h1 + h2 = 1
  double epsilon = 1e-3;  // > 0
  // |J_a| below this triggers the median guard; 0 disables it. The paper saw J_a > 1 in most
  // cases; at 0.1 the effective gain lambda / J_a is already ten times the nominal one.
  double j_a_min = 0.1;
  // omega += -lateral_gain * e_lat (see the file comment), 1/s; 0 = the paper's law.
  double lateral_gain = 4.0;
  // Lines with a residual above outlier_k robust scales are left out (see the file comment);
  // 0 = every matched line, the paper's law.
  double outlier_k = 3.0;
  double outlier_floor = 0.01;  // lower bound of the robust scale, normalized image units
  std::size_t min_lines = 3;     // fewer matched lines: no command (too_few_lines)
  std::size_t max_lines = 1024;  // scratch capacity; more lines still work but allocate

  // lambda, h1, h2, epsilon, lateral_gain, outlier_k and j_a_min from the config;
  // outlier_floor keeps the default above.
  [[nodiscard]] static IbvsParams fromConfig(const core::ControlConfig& c) noexcept;
};

enum class IbvsStatus : std::uint8_t {
  ok,             // eq. (14) over all matched lines
  guarded,        // eq. (14) over the median subset or the near-vertical lines (|J_a| too small)
  too_few_lines,  // fewer than min_lines matched; omega = 0
  degenerate,     // |J_a| too small even on the median subset; omega = 0, stop
  invalid_input,  // arrays of different lengths or non-finite values; omega = 0, stop
};

[[nodiscard]] const char* toString(IbvsStatus s) noexcept;

struct IbvsResult {
  IbvsStatus status = IbvsStatus::invalid_input;
  double omega = 0.0;  // rad/s, > 0 turns left
  // Over the lines the command was computed from (the full set, or the median subset).
  double X_a = 0.0;
  double X_N = 0.0;
  double X_NN = 0.0;
  double J_a = 0.0;
  double error = 0.0;             // h1 (X_a - X_N) + h2 (X_a - X_NN)
  double J_a_full = 0.0;          // J_a over all matched lines (differs from J_a when guarded)
  double e_lat = 0.0;             // the lateral error, rad (0 when not computed)
  std::size_t lateral_lines = 0;  // lines e_lat was computed from (0: no lateral term)
  std::size_t lines_matched = 0;
  std::size_t lines_rejected = 0;  // left out as inconsistent with the majority (outlier_k)
  std::size_t lines_used = 0;

  [[nodiscard]] bool usable() const noexcept { return status == IbvsStatus::ok || status == IbvsStatus::guarded; }
};

class IbvsLaw {
 public:
  // Throws std::invalid_argument naming the parameter at fault.
  explicit IbvsLaw(IbvsParams params = {});

  // I_a[i], I_N[i], I_NN[i] are the same physical line seen in the three images. I_NN may be
  // empty: then the law is eq. (13), omega = -lambda / (J_a +- epsilon) (X_a - X_N).
  // y_mid_N[i] is the normalized image y of the midpoint of I_N's segment i, for the lateral
  // term; empty (or lateral_gain = 0) leaves it out.
  [[nodiscard]] IbvsResult compute(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                                   std::span<const ImageLine> I_NN, std::span<const double> y_mid_N = {});

  [[nodiscard]] const IbvsParams& params() const noexcept { return params_; }

 private:
  // eq. (9), (12), (14) over the lines listed in `subset` (all lines when empty).
  void evaluate(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N, std::span<const ImageLine> I_NN,
                std::span<const std::size_t> subset, IbvsResult& out) const noexcept;

  // The fallback on the lines within 45 deg of vertical (see the file comment).
  IbvsResult& nearVertical(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                           std::span<const ImageLine> I_NN, IbvsResult& out);

  // eq. (14) and its guard, without the lateral term.
  IbvsResult computeCentroid(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                             std::span<const ImageLine> I_NN);
  // eq. (14) and the guard on lines already checked (sizes, finiteness, min_lines).
  void guardedLaw(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N, std::span<const ImageLine> I_NN,
                  IbvsResult& out);
  // The lines consistent with the majority into kept_a_, kept_N_, kept_NN_; false when the
  // rejection does not apply or would keep every line (see the file comment).
  bool rejectOutliers(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N, std::span<const ImageLine> I_NN);
  // e_lat into out (see the file comment); uses sorted_ as scratch.
  void lateral(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N, std::span<const double> y_mid_N,
               IbvsResult& out);

  IbvsParams params_;
  std::vector<double> errors_;
  std::vector<double> sorted_;
  std::vector<std::size_t> order_;
  std::vector<ImageLine> kept_a_;
  std::vector<ImageLine> kept_N_;
  std::vector<ImageLine> kept_NN_;
};

}  // namespace linenav::control
