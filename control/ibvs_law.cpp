// SPDX-License-Identifier: MIT
// eq. (9)-(14) and the median guard; see ibvs_law.hpp for the rule.
#include "linenav/control/ibvs_law.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

#include "linenav/core/enum_names.hpp"

namespace linenav::control {
namespace {

bool finite(std::span<const ImageLine> lines) noexcept {
  return std::all_of(lines.begin(), lines.end(),
                     [](const ImageLine& l) { return std::isfinite(l.rho) && std::isfinite(l.theta); });
}

// Median of a non-empty vector; reorders it.
double median(std::vector<double>& v) {
  const std::size_t n = v.size();
  const std::size_t mid = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (n % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  return m;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("IbvsParams: " + what);
}

}  // namespace

IbvsParams IbvsParams::fromConfig(const core::ControlConfig& c) noexcept {
  IbvsParams p;
  p.lambda = c.lambda;
  p.h1 = c.h1;
  p.h2 = c.h2;
  p.epsilon = c.epsilon;
  p.lateral_gain = c.lateral_gain;
  p.outlier_k = c.outlier_k;
  p.j_a_min = c.j_a_min;
  return p;
}

namespace {
constexpr core::EnumNames<IbvsStatus, 5> kIbvsStatusNames{
    {"ok", "guarded", "too_few_lines", "degenerate", "invalid_input"}};
static_assert(kIbvsStatusNames.size() == static_cast<std::size_t>(IbvsStatus::invalid_input) + 1);
}  // namespace

const char* toString(IbvsStatus s) noexcept {
  return kIbvsStatusNames.name(s);
}

IbvsLaw::IbvsLaw(IbvsParams params) : params_(params) {
  require(std::isfinite(params_.lambda) && params_.lambda > 0.0,
          "lambda = " + std::to_string(params_.lambda) + ": must be > 0");
  require(params_.h1 >= 0.0 && params_.h1 <= 1.0, "h1 = " + std::to_string(params_.h1) + ": must be in [0, 1]");
  require(params_.h2 >= 0.0 && params_.h2 <= 1.0, "h2 = " + std::to_string(params_.h2) + ": must be in [0, 1]");
  require(std::abs(params_.h1 + params_.h2 - 1.0) <= 1e-9,
          "h1 + h2 = " + std::to_string(params_.h1 + params_.h2) + ": must be 1 (eq. 14)");
  require(std::isfinite(params_.epsilon) && params_.epsilon > 0.0,
          "epsilon = " + std::to_string(params_.epsilon) + ": must be > 0");
  require(std::isfinite(params_.j_a_min) && params_.j_a_min >= 0.0,
          "j_a_min = " + std::to_string(params_.j_a_min) + ": must be >= 0");
  require(std::isfinite(params_.lateral_gain) && params_.lateral_gain >= 0.0,
          "lateral_gain = " + std::to_string(params_.lateral_gain) + ": must be >= 0");
  require(std::isfinite(params_.outlier_k) && params_.outlier_k >= 0.0,
          "outlier_k = " + std::to_string(params_.outlier_k) + ": must be >= 0");
  require(std::isfinite(params_.outlier_floor) && params_.outlier_floor > 0.0,
          "outlier_floor = " + std::to_string(params_.outlier_floor) + ": must be > 0");
  require(params_.min_lines >= 1, "min_lines = 0: must be >= 1");
  errors_.reserve(params_.max_lines);
  sorted_.reserve(params_.max_lines);
  order_.reserve(params_.max_lines);
  kept_a_.reserve(params_.max_lines);
  kept_N_.reserve(params_.max_lines);
  kept_NN_.reserve(params_.max_lines);
}

void IbvsLaw::evaluate(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N, std::span<const ImageLine> I_NN,
                       std::span<const std::size_t> subset, IbvsResult& out) const noexcept {
  const bool have_NN = !I_NN.empty();
  const std::size_t n = subset.empty() ? I_a.size() : subset.size();
  double sum_a = 0.0;
  double sum_N = 0.0;
  double sum_NN = 0.0;
  double sum_J = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = subset.empty() ? k : subset[k];
    sum_a += footAbscissa(I_a[i]);  // eq. (9)
    sum_N += footAbscissa(I_N[i]);
    if (have_NN) sum_NN += footAbscissa(I_NN[i]);
    sum_J += jaTerm(I_a[i]);  // eq. (12)
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  out.X_a = sum_a * inv_n;
  out.X_N = sum_N * inv_n;
  out.X_NN = have_NN ? sum_NN * inv_n : 0.0;
  out.J_a = sum_J * inv_n;
  out.lines_used = n;
  // eq. (14); without I_NN, eq. (13).
  out.error = have_NN ? params_.h1 * (out.X_a - out.X_N) + params_.h2 * (out.X_a - out.X_NN) : out.X_a - out.X_N;
  const double denominator = out.J_a >= 0.0 ? out.J_a + params_.epsilon : out.J_a - params_.epsilon;
  out.omega = -params_.lambda / denominator * out.error;
}

IbvsResult IbvsLaw::compute(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                            std::span<const ImageLine> I_NN, std::span<const double> y_mid_N) {
  IbvsResult out = computeCentroid(I_a, I_N, I_NN);
  if (!out.usable() || params_.lateral_gain <= 0.0 || y_mid_N.size() != I_a.size()) return out;
  lateral(I_a, I_N, y_mid_N, out);
  if (out.lateral_lines > 0) out.omega -= params_.lateral_gain * out.e_lat;
  return out;
}

void IbvsLaw::lateral(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N, std::span<const double> y_mid_N,
                      IbvsResult& out) {
  constexpr double kRhoMax = 0.15;   // the line passes near the principal point
  constexpr double kCos2Min = 0.05;  // not horizontal in the image
  constexpr double kCos2Max = 0.95;  // not vertical in the image
  constexpr double kYMidMin = 0.03;  // clearly above or below the horizon row
  constexpr double kMaxTurn = 0.35;  // rad; more is a mismatch
  sorted_.clear();
  for (std::size_t i = 0; i < I_a.size(); ++i) {
    const ImageLine& n = I_N[i];
    const double c = std::cos(n.theta);
    if (std::abs(n.rho) > kRhoMax || c * c < kCos2Min || c * c > kCos2Max || !std::isfinite(y_mid_N[i]) ||
        std::abs(y_mid_N[i]) < kYMidMin) {
      continue;
    }
    const double d = std::remainder(I_a[i].theta - n.theta, std::numbers::pi);
    if (std::abs(d) > kMaxTurn) continue;
    sorted_.push_back(y_mid_N[i] > 0.0 ? d : -d);
  }
  if (sorted_.size() < params_.min_lines) return;
  out.lateral_lines = sorted_.size();
  out.e_lat = -median(sorted_);
}

IbvsResult IbvsLaw::computeCentroid(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                                    std::span<const ImageLine> I_NN) {
  IbvsResult out;
  out.lines_matched = I_a.size();
  if (I_N.size() != I_a.size() || (!I_NN.empty() && I_NN.size() != I_a.size()) || !finite(I_a) || !finite(I_N) ||
      !finite(I_NN)) {
    out.status = IbvsStatus::invalid_input;
    return out;
  }
  if (I_a.size() < params_.min_lines) {
    out.status = IbvsStatus::too_few_lines;
    return out;
  }
  if (rejectOutliers(I_a, I_N, I_NN)) {
    out.lines_rejected = I_a.size() - kept_a_.size();
    const std::span<const ImageLine> NN = I_NN.empty() ? std::span<const ImageLine>{} : std::span<const ImageLine>(kept_NN_);
    guardedLaw(kept_a_, kept_N_, NN, out);
  } else {
    guardedLaw(I_a, I_N, I_NN, out);
  }
  return out;
}

bool IbvsLaw::rejectOutliers(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                             std::span<const ImageLine> I_NN) {
  constexpr double kNearVertical = 0.5;  // J_i of a line within about 45 deg of vertical
  const std::size_t n = I_a.size();
  if (params_.outlier_k <= 0.0 || n < 2 * params_.min_lines) return false;
  const bool have_NN = !I_NN.empty();
  errors_.resize(n);
  sorted_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const double X_a = footAbscissa(I_a[i]);
    errors_[i] = have_NN ? params_.h1 * (X_a - footAbscissa(I_N[i])) + params_.h2 * (X_a - footAbscissa(I_NN[i]))
                         : X_a - footAbscissa(I_N[i]);
    const double J = jaTerm(I_a[i]);
    if (J >= kNearVertical) sorted_.push_back(errors_[i] / J);
  }
  if (sorted_.size() < params_.min_lines) return false;
  const double psi = median(sorted_);
  sorted_.resize(n);
  for (std::size_t i = 0; i < n; ++i) sorted_[i] = std::abs(errors_[i] - jaTerm(I_a[i]) * psi);
  // errors_ becomes the residuals (sorted_ is reordered by the median).
  for (std::size_t i = 0; i < n; ++i) errors_[i] = sorted_[i];
  const double scale = std::max(1.4826 * median(sorted_), params_.outlier_floor);
  kept_a_.clear();
  kept_N_.clear();
  kept_NN_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (errors_[i] > params_.outlier_k * scale) continue;
    kept_a_.push_back(I_a[i]);
    kept_N_.push_back(I_N[i]);
    if (have_NN) kept_NN_.push_back(I_NN[i]);
  }
  return kept_a_.size() >= params_.min_lines && kept_a_.size() < n;
}

void IbvsLaw::guardedLaw(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                         std::span<const ImageLine> I_NN, IbvsResult& out) {
  evaluate(I_a, I_N, I_NN, {}, out);
  out.J_a_full = out.J_a;
  if (std::abs(out.J_a) >= params_.j_a_min) {
    out.status = IbvsStatus::ok;
    return;
  }

  // The median guard.
  const std::size_t n = I_a.size();
  const std::size_t keep = std::max(params_.min_lines, (n + 1) / 2);
  if (keep >= n) {
    nearVertical(I_a, I_N, I_NN, out);
    return;
  }
  errors_.resize(n);
  for (std::size_t i = 0; i < n; ++i) errors_[i] = footAbscissa(I_a[i]) - footAbscissa(I_N[i]);
  sorted_.assign(errors_.begin(), errors_.end());
  const double median_error = median(sorted_);
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), std::size_t{0});
  const auto nearer = [&](std::size_t i, std::size_t j) {
    const double di = std::abs(errors_[i] - median_error);
    const double dj = std::abs(errors_[j] - median_error);
    return di < dj || (di == dj && i < j);
  };
  std::nth_element(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(keep), order_.end(), nearer);
  std::sort(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(keep));
  evaluate(I_a, I_N, I_NN, std::span<const std::size_t>(order_.data(), keep), out);
  if (std::abs(out.J_a) >= params_.j_a_min) {
    out.status = IbvsStatus::guarded;
    return;
  }
  nearVertical(I_a, I_N, I_NN, out);
}

IbvsResult& IbvsLaw::nearVertical(std::span<const ImageLine> I_a, std::span<const ImageLine> I_N,
                                  std::span<const ImageLine> I_NN, IbvsResult& out) {
  order_.clear();
  for (std::size_t i = 0; i < I_a.size(); ++i) {
    const double c = std::cos(I_a[i].theta);
    if (c * c >= 0.5) order_.push_back(i);
  }
  if (order_.size() < params_.min_lines) {
    out.status = IbvsStatus::degenerate;
    out.omega = 0.0;
    return out;
  }
  evaluate(I_a, I_N, I_NN, std::span<const std::size_t>(order_.data(), order_.size()), out);
  if (std::abs(out.J_a) < params_.j_a_min) {  // only when j_a_min > 0.5
    out.status = IbvsStatus::degenerate;
    out.omega = 0.0;
    return out;
  }
  out.status = IbvsStatus::guarded;
  return out;
}

}  // namespace linenav::control
