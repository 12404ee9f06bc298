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
// compute() allocates nothing for up to max_lines lines (scratch reserved at construction).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "linenav/control/line_interaction.hpp"
#include "linenav/core/config.hpp"

namespace linenav::control {

struct IbvsParams {
  double lambda = 0.5;    // gain, > 0
  double h1 = 0.6;        // weight of X_a - X_N
  double h2 = 0.4;        // weight of X_a - X_NN; h1 + h2 = 1
  double epsilon = 1e-3;  // > 0
  // |J_a| below this triggers the median guard; 0 disables it. The paper saw J_a > 1 in most
  // cases; at 0.1 the effective gain lambda / J_a is already ten times the nominal one.
  double j_a_min = 0.1;
  std::size_t min_lines = 3;     // fewer matched lines: no command (too_few_lines)
  std::size_t max_lines = 1024;  // scratch capacity; more lines still work but allocate

  // lambda, h1, h2, epsilon from the config; the guard keeps the defaults above.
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
  double error = 0.0;     // h1 (X_a - X_N) + h2 (X_a - X_NN)
  double J_a_full = 0.0;  // J_a over all matched lines (differs from J_a when guarded)
  std::size_t lines_matched = 0;
  std::size_t lines_used = 0;

  [[nodiscard]] bool usable() const noexcept { return status == IbvsStatus::ok || status == IbvsStatus::guarded; }
};

class IbvsLaw {
 public:
  // Throws std::invalid_argument naming the parameter at fault.
  explicit IbvsLaw(IbvsParams params = {});

  // I_a[i], I_N[i], I_NN[i] are the same physical line seen in the three images. I_NN may be
  // empty: then the law is eq. (13), omega = -lambda / (J_a +- epsilon) (X_a - X_N).
  [[nodiscard]] IbvsResult compute(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                                   std::span<const ImageLine> I_NN);

  [[nodiscard]] const IbvsParams& params() const noexcept { return params_; }

 private:
  // eq. (9), (12), (14) over the lines listed in `subset` (all lines when empty).
  void evaluate(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N, std::span<const ImageLine> I_NN,
                std::span<const std::size_t> subset, IbvsResult& out) const noexcept;

  // The fallback on the lines within 45 deg of vertical (see the file comment).
  IbvsResult& nearVertical(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                           std::span<const ImageLine> I_NN, IbvsResult& out);

  IbvsParams params_;
  std::vector<double> errors_;
  std::vector<double> sorted_;
  std::vector<std::size_t> order_;
};

}  // namespace linenav::control
