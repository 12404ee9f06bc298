// SPDX-License-Identifier: MIT
// The obstacle governor's state machine and corridor geometry; see obstacle_governor.hpp.
#include "linenav/control/obstacle_governor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace linenav::control {

namespace {

std::string fault(const char* name, double value, const char* expected) {
  return std::string("obstacle.") + name + " = " + std::to_string(value) + ": " + expected;
}

bool finite(double x) noexcept {
  return std::isfinite(x);
}

constexpr double kMaxCurvature = 20.0;  // 1/m: arcs tighter than 5 cm are a rotation in place

}  // namespace

std::optional<std::string> ObstacleGovernorParams::validate() const {
  if (!(finite(stop_distance) && stop_distance > 0.0)) return fault("stop_distance", stop_distance, "must be > 0 m");
  if (!(finite(slow_distance) && slow_distance > stop_distance)) {
    return fault("slow_distance", slow_distance, "must be > stop_distance");
  }
  if (!(finite(corridor_margin) && corridor_margin >= 0.0)) {
    return fault("corridor_margin", corridor_margin, "must be >= 0 m");
  }
  if (!(finite(creep_speed) && creep_speed > 0.0)) return fault("creep_speed", creep_speed, "must be > 0 m/s");
  if (!(finite(deceleration) && deceleration > 0.0)) return fault("deceleration", deceleration, "must be > 0 m/s^2");
  if (!(finite(reaction_time) && reaction_time >= 0.0)) return fault("reaction_time", reaction_time, "must be >= 0 s");
  if (!(finite(resume_distance) && resume_distance >= 0.0)) {
    return fault("resume_distance", resume_distance, "must be >= 0 m");
  }
  if (!(finite(resume_delay_s) && resume_delay_s >= 0.0))
    return fault("resume_delay_s", resume_delay_s, "must be >= 0 s");
  if (!(finite(resume_accel) && resume_accel > 0.0)) return fault("resume_accel", resume_accel, "must be > 0 m/s^2");
  if (!(finite(rotate_margin) && rotate_margin >= 0.0)) return fault("rotate_margin", rotate_margin, "must be >= 0 m");
  if (!(finite(silent_timeout_s) && silent_timeout_s > 0.0)) {
    return fault("silent_timeout_s", silent_timeout_s, "must be > 0 s");
  }
  if (!(finite(cone_spread) && cone_spread >= 0.0 && cone_spread <= 1.0)) {
    return fault("cone_spread", cone_spread, "must be in [0, 1]");
  }
  return std::nullopt;
}

ObstacleGovernorParams ObstacleGovernorParams::fromConfig(const core::ObstacleConfig& c) noexcept {
  return ObstacleGovernorParams{c};
}

ObstacleGovernor::ObstacleGovernor(ObstacleGovernorParams params, ObstacleGeometry geometry)
    : params_(params), geometry_(std::move(geometry)) {
  if (const auto error = params_.validate()) throw std::invalid_argument(*error);
  const ObstacleGeometry& g = geometry_;
  if (g.sonar.empty()) throw std::invalid_argument("obstacle governor: the robot model has no sonar");
  if (g.front_count == 0 || g.front_count > g.sonar.size()) {
    throw std::invalid_argument("obstacle governor: front_count = " + std::to_string(g.front_count) +
                                ": must be in [1, " + std::to_string(g.sonar.size()) + "]");
  }
  if (!(g.cone > 0.0 && g.cone < std::numbers::pi))
    throw std::invalid_argument("obstacle governor: cone must be in (0, pi)");
  if (!(g.max_range > 0.0 && g.length_front > 0.0 && g.half_width > 0.0 && g.radius > 0.0)) {
    throw std::invalid_argument("obstacle governor: max_range, length_front, half_width and radius must be > 0");
  }
  last_seen_.assign(g.sonar.size(), core::Timestamp{});
}

void ObstacleGovernor::reset() noexcept {
  status_ = ObstacleStatus{};
  last_v_ = 0.0;
  blocked_since_ = {};
  clear_since_ = {};
  resume_start_ = {};
}

bool ObstacleGovernor::fresh(const ObstacleInput& in, std::size_t i) const noexcept {
  if (i >= in.range_m.size() || i >= in.time.size()) return false;
  const core::Timestamp t = in.time[i];
  const double r = in.range_m[i];
  return t != core::Timestamp{} && core::toSeconds(in.now - t) <= params_.silent_timeout_s && finite(r) && r >= 0.0;
}

void ObstacleGovernor::noteReadings(const ObstacleInput& in) noexcept {
  const std::size_t n = std::min({in.range_m.size(), in.time.size(), last_seen_.size()});
  for (std::size_t i = 0; i < n; ++i) {
    const core::Timestamp t = in.time[i];
    if (t == core::Timestamp{} || t == last_seen_[i]) continue;
    last_seen_[i] = t;
    ++counters_.readings;
    if (!(finite(in.range_m[i]) && in.range_m[i] >= 0.0)) ++counters_.garbage_readings;
  }
}

bool ObstacleGovernor::frontSilent(const ObstacleInput& in) const noexcept {
  for (std::size_t i = 0; i < geometry_.front_count; ++i) {
    if (fresh(in, i)) return false;
  }
  return true;
}

ObstacleGovernor::Nearest ObstacleGovernor::nearestInCorridor(const ObstacleInput& in,
                                                              double curvature) const noexcept {
  Nearest best;
  const double half_corridor = geometry_.half_width + params_.corridor_margin;
  const double spread = params_.cone_spread * geometry_.cone / 2.0;
  const bool straight = std::abs(curvature) < 1e-3;
  const double R = straight ? 0.0 : 1.0 / curvature;  // signed: the arc's centre is (0, R)
  for (std::size_t i = 0; i < geometry_.sonar.size(); ++i) {
    if (!fresh(in, i)) continue;
    const double r = in.range_m[i];
    if (r >= geometry_.max_range) continue;  // no echo
    const RangeSensor& s = geometry_.sonar[i];
    for (const double da : {-spread, 0.0, spread}) {
      const double a = s.heading + da;
      const double px = s.x + r * std::cos(a);
      const double py = s.y + r * std::sin(a);
      double along = 0.0;
      double lateral = 0.0;
      if (straight) {
        if (px < 0.0) continue;  // behind the rotation centre: not where the robot goes
        along = px;
        lateral = std::abs(py);
      } else {
        const double dy = py - R;
        lateral = std::abs(std::hypot(px, dy) - std::abs(R));
        // Angle swept from the robot to the point, in the direction of travel.
        double phi = R > 0 ? std::atan2(dy, px) + std::numbers::pi / 2 : std::numbers::pi / 2 - std::atan2(dy, px);
        phi = std::fmod(phi + 4.0 * std::numbers::pi, 2.0 * std::numbers::pi);
        if (phi > std::numbers::pi) continue;  // behind, or more than half a turn away
        along = phi * std::abs(R);
      }
      if (lateral > half_corridor) continue;
      const double gap = along - geometry_.length_front;
      if (best.transducer < 0 || gap < best.gap) best = {static_cast<int>(i), r, gap};
    }
  }
  return best;
}

bool ObstacleGovernor::somethingWithinRotationRadius(const ObstacleInput& in) const noexcept {
  const double limit = geometry_.radius + params_.rotate_margin;
  const double spread = params_.cone_spread * geometry_.cone / 2.0;
  for (std::size_t i = 0; i < geometry_.sonar.size(); ++i) {
    if (!fresh(in, i)) continue;
    const double r = in.range_m[i];
    if (r >= geometry_.max_range) continue;
    const RangeSensor& s = geometry_.sonar[i];
    for (const double da : {-spread, 0.0, spread}) {
      const double a = s.heading + da;
      if (std::hypot(s.x + r * std::cos(a), s.y + r * std::sin(a)) <= limit) return true;
    }
  }
  return false;
}

GovernorOutput ObstacleGovernor::update(core::VelocityCommand command, const ObstacleInput& in) noexcept {
  if (!params_.enabled) {
    status_ = ObstacleStatus{};
    status_.state = ObstacleState::disabled;
    return {command, status_};
  }
  noteReadings(in);
  // Only forward motion is governed; anything else does not pass.
  double v_in = command.v;
  double omega_in = command.omega;
  if (!finite(v_in) || !finite(omega_in) || v_in < 0.0) {
    v_in = 0.0;
    omega_in = 0.0;
  }
  const double curvature = v_in > 1e-6 ? std::clamp(omega_in / v_in, -kMaxCurvature, kMaxCurvature) : 0.0;
  const Nearest nearest = nearestInCorridor(in, curvature);
  const bool bumper = in.front_bumpers != 0;
  const bool silent = frontSilent(in);
  const double stop_gap =
      params_.stop_distance + last_v_ * params_.reaction_time + last_v_ * last_v_ / (2.0 * params_.deceleration);
  const bool obstacle_stop = nearest.transducer >= 0 && nearest.gap <= stop_gap;
  const BlockReason cause = bumper          ? BlockReason::bumper
                            : obstacle_stop ? BlockReason::obstacle
                            : silent        ? BlockReason::sonar_silent
                                            : BlockReason::none;

  ObstacleStatus st;
  st.transducer = nearest.transducer;
  st.nearest_range = nearest.range;
  st.nearest_gap = nearest.gap;
  if (status_.state != ObstacleState::blocked) {
    if (cause != BlockReason::none) {
      st.state = ObstacleState::blocked;
      st.reason = cause;
      blocked_since_ = in.now;
      clear_since_ = {};
      resume_start_ = {};
      ++counters_.blocks;
      if (cause == BlockReason::sonar_silent) ++counters_.silent_blocks;
    }
  } else {
    st.state = ObstacleState::blocked;
    // Clear for resuming needs more room than stopping did: no chatter at the threshold.
    const bool near = nearest.transducer >= 0 && nearest.gap <= params_.stop_distance + params_.resume_distance;
    st.reason = cause != BlockReason::none ? cause : near ? BlockReason::obstacle : status_.reason;
    if (!bumper && !silent && !near) {
      if (clear_since_ == core::Timestamp{}) clear_since_ = in.now;
      st.clear_s = core::toSeconds(in.now - clear_since_);
      if (st.clear_s >= params_.resume_delay_s) {
        st.state = ObstacleState::clear;
        st.reason = BlockReason::none;
        st.clear_s = 0.0;
        resume_start_ = in.now;
      }
    } else {
      clear_since_ = {};
    }
    if (st.state == ObstacleState::blocked) st.blocked_s = core::toSeconds(in.now - blocked_since_);
  }

  core::VelocityCommand out{};
  const bool rotation_in_place = v_in == 0.0 && omega_in != 0.0;
  if (st.state == ObstacleState::blocked) {
    if (rotation_in_place && !bumper && !somethingWithinRotationRadius(in)) {
      out.omega = omega_in;
    } else if (rotation_in_place) {
      st.rotation_refused = true;
    }
    st.speed_factor = 0.0;
  } else if (rotation_in_place) {
    if (bumper || somethingWithinRotationRadius(in)) {
      st.rotation_refused = true;
      st.speed_factor = 0.0;
    } else {
      out.omega = omega_in;
    }
  } else {
    double cap = v_in;
    if (nearest.transducer >= 0 && nearest.gap <= params_.slow_distance) {
      st.state = ObstacleState::slowing;
      const double span = params_.slow_distance - params_.stop_distance;
      const double frac = std::clamp((nearest.gap - params_.stop_distance) / span, 0.0, 1.0);
      const double creep = std::min(params_.creep_speed, v_in);
      const double room = std::max(nearest.gap - params_.stop_distance, 0.0);
      const double v_brake = std::sqrt(2.0 * params_.deceleration * room);  // can still stop in time
      cap = std::min({cap, creep + (v_in - creep) * frac, std::max(v_brake, creep)});
    } else {
      st.state = ObstacleState::clear;
    }
    if (resume_start_ != core::Timestamp{}) {
      const double v_ramp = params_.resume_accel * std::max(core::toSeconds(in.now - resume_start_), 0.0);
      if (v_ramp >= v_in && v_in > 0.0) {
        resume_start_ = {};
      } else {
        cap = std::min(cap, v_ramp);
        st.resuming = true;
      }
    }
    const double s = v_in > 0.0 ? std::clamp(cap / v_in, 0.0, 1.0) : (v_in == 0.0 && omega_in == 0.0 ? 1.0 : 0.0);
    st.speed_factor = s;
    out = {v_in * s, omega_in * s};
  }
  if (st.rotation_refused) ++counters_.rotations_refused;
  last_v_ = out.v;
  status_ = st;
  return {out, status_};
}

}  // namespace linenav::control
