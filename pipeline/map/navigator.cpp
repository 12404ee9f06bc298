// SPDX-License-Identifier: MIT
// The repeat phase per frame; see navigator.hpp.
#include "linenav/pipeline/map/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "linenav/core/enum_names.hpp"
#include "linenav/pipeline/map/graph.hpp"
#include "linenav/pipeline/map/map_store.hpp"

namespace linenav {

namespace {
constexpr core::EnumNames<NavPhase, 6> kNavPhaseNames{
    {"initializing", "following", "holding", "bridging", "lost", "end_of_map"}};
static_assert(kNavPhaseNames.size() == static_cast<std::size_t>(NavPhase::end_of_map) + 1);
}  // namespace

const char* toString(NavPhase p) noexcept {
  return kNavPhaseNames.name(p);
}

NavState stateOf(NavPhase p) noexcept {
  switch (p) {
    case NavPhase::initializing:
      return NavState::initializing;
    case NavPhase::following:
    case NavPhase::holding:
    case NavPhase::bridging:
      return NavState::navigating;
    case NavPhase::lost:
      return NavState::lost;
    case NavPhase::end_of_map:
      return NavState::end_of_map;
  }
  return NavState::lost;
}

namespace {
constexpr core::EnumNames<EndReason, 5> kEndReasonNames{{"none", "last_key", "arrived", "distance", "passed"}};
static_assert(kEndReasonNames.size() == static_cast<std::size_t>(EndReason::passed) + 1);
}  // namespace

const char* toString(EndReason r) noexcept {
  return kEndReasonNames.name(r);
}

NavigatorOptions NavigatorOptions::fromConfig(const core::DaemonConfig& c) {
  NavigatorOptions o;
  o.navigation = c.navigation;
  o.control = c.control;
  o.extractor = features::ExtractorOptions::fromConfig(c.features);
  o.match = matching::Match2Options::fromConfig(c.matching);
  o.initial_agreement = c.navigation.initial_agreement;
  o.degenerate_hold_s = c.navigation.degenerate_hold_s;
  o.degenerate_decay_s = c.navigation.degenerate_decay_s;
  return o;
}

namespace {

constexpr double kOmegaAverage_s = 1.0;  // time constant of the omega a bridge turns on
// The least taught turn over a bridge's window that counts as a turn: above the heading drift
// of wheel odometry over a few metres of straight corridor (a few hundredths of a radian),
// far below any corner. A loss while turning where the map shows less is not bridged.
constexpr double kMinBridgeTurn = 0.2;
// Frames in a row the view must have reached the last key image's (viewScale <= 1).
constexpr int kArrivalFrames = 2;
// The order statistic of the lines' scale ratios the arrival is judged on: an upper quartile,
// not the median. Before the end every line of the scene ahead shows a ratio > 1; but a floor
// or ceiling of identical tiles aliases when the distance left is near a multiple of the tile
// length (a tile line matched to its look-alike whole tiles further on shows a ratio near 1
// wherever the robot is), and lines receding along the path (floor-wall edges, rails) give
// ratios that follow where the image border cuts them. Measured in the obstacle daemon test's
// corridor (tests/integration/worlds/sonar_corridor.yaml, 0.5 m floor tiles, the look-alikes
// 1.0 m apart): with the median, 5-9 frames between 1.08 and 0.96 m before the end read
// 0.95-1.04, and 1 of 5 runs ended there (two such frames in a row, 0.90 m short); rendered
// without noise along that stretch, the upper quartile read >= 1.13 on every frame and first
// <= 1 one centimetre after the median at the real end. Arrival means the whole view has
// reached the key image's scale: where the view is clean every quantile agrees.
constexpr double kArrivalQuantile = 0.75;

// The lines of two-view matches (I_a, key image k) for the law, with the normalized y of
// the midpoint of k's segment (the lateral term's).
void twoViewLines(const features::Features& I_a, const features::Features& k, std::span<const matching::Match> matches,
                  std::vector<control::ImageLine>& l_a, std::vector<control::ImageLine>& l_k,
                  std::vector<double>& y_mid_k) {
  l_a.clear();
  l_k.clear();
  y_mid_k.clear();
  for (const matching::Match& m : matches) {
    const features::Segment& a = I_a.segments[static_cast<std::size_t>(m.a)];
    const features::Segment& s = k.segments[static_cast<std::size_t>(m.b)];
    l_a.push_back({a.rho, a.theta});
    l_k.push_back({s.rho, s.theta});
    y_mid_k.push_back(0.5 * (s.an.y + s.bn.y));
  }
}

map::LocalizerParams localizerParams(const NavigatorOptions& o) {
  map::LocalizerParams p;
  p.match = o.match;
  p.switching = map::SwitchingParams::fromConfig(o.navigation);
  p.min_matches = o.navigation.min_matches;
  p.segment_check = o.navigation.segment_check;
  p.ambiguity_ratio = o.navigation.ambiguity_ratio;
  return p;
}

features::ExtractorOptions extractorFor(const map::Map& m, features::ExtractorOptions o) {
  // Descriptors must be of the map's kind, computed on an image smoothed alike, or frames
  // would match the key images poorly.
  o.descriptor = m.params().descriptor;
  o.describe_smoothing = m.params().describe_smoothing_px;
  return o;
}

}  // namespace

Navigator::Navigator(map::Map map, NavigatorOptions options)
    : map_(std::make_unique<map::Map>(std::move(map))),
      options_(options),
      route_(*map_, options.match),
      extractor_(map_->intrinsics(), extractorFor(*map_, options.extractor)),
      localizer_(*map_, localizerParams(options)),
      end_matcher_(options.match),
      law_(control::IbvsParams::fromConfig(options.control)),
      speed_(control::SpeedProfileParams::fromConfig(options.control)) {
  if (!map::isLinear(*map_)) {
    throw std::invalid_argument("navigator: the map branches (routes: " + map::routeList(*map_) +
                                "); navigate one planned route of it (map::routeView)");
  }
  nodes_.resize(map_->size());
  for (std::size_t i = 0; i < nodes_.size(); ++i) nodes_[i] = static_cast<int>(i);
  std::vector<map::Edge> along = map_->edges();  // linear: one edge out of each key image but the last
  std::sort(along.begin(), along.end(), [](const map::Edge& a, const map::Edge& b) { return a.from < b.from; });
  for (const map::Edge& e : along) {
    const std::size_t at = route_name_.rfind(" > ");
    const std::string current = at == std::string::npos ? route_name_ : route_name_.substr(at + 3);
    if (route_name_.empty()) {
      route_name_ = e.route;
    } else if (e.route != current) {
      route_name_ += " > " + e.route;
    }
  }
  for (const auto& [name, seconds] : {std::pair{"degenerate_hold_s", options_.degenerate_hold_s},
                                      std::pair{"degenerate_decay_s", options_.degenerate_decay_s}}) {
    if (!(seconds >= 0.0 && seconds <= 10.0)) {
      throw std::invalid_argument(std::string("NavigatorOptions: ") + name + " = " + std::to_string(seconds) +
                                  ": must be in [0, 10] s");
    }
  }
  const core::NavigationConfig& nc = options_.navigation;
  if (!(nc.bridge_rad >= 0.0 && nc.bridge_rad <= 3.2) || !(nc.bridge_s >= 0.0 && nc.bridge_s <= 60.0) ||
      nc.bridge_keys < 1) {
    throw std::invalid_argument("NavigatorOptions: navigation.bridge_rad = " + std::to_string(nc.bridge_rad) +
                                ", bridge_s = " + std::to_string(nc.bridge_s) + ", bridge_keys = " +
                                std::to_string(nc.bridge_keys) + ": must be in [0, 3.2] rad, [0, 60] s, >= 1");
  }
  if (!(nc.end_slow_m >= 0.0 && nc.end_slow_m <= 10.0) || !(nc.end_speed > 0.0 && nc.end_speed <= 1.2)) {
    throw std::invalid_argument("NavigatorOptions: navigation.end_slow_m = " + std::to_string(nc.end_slow_m) +
                                ", end_speed = " + std::to_string(nc.end_speed) +
                                ": must be in [0, 10] m and (0, 1.2] m/s");
  }
  if (!(nc.ambiguity_ratio >= 0.0 && nc.ambiguity_ratio <= 1.0) || nc.switch_trial_frames < 0) {
    throw std::invalid_argument("NavigatorOptions: navigation.ambiguity_ratio = " + std::to_string(nc.ambiguity_ratio) +
                                ", switch_trial_frames = " + std::to_string(nc.switch_trial_frames) +
                                ": must be in [0, 1] and >= 0");
  }
  if (options_.initial_agreement < 1) {
    throw std::invalid_argument("NavigatorOptions: initial_agreement = " + std::to_string(options_.initial_agreement) +
                                ": must be >= 1");
  }
  const std::size_t reserve = 1024;
  l_a_.reserve(reserve);
  l_N_.reserve(reserve);
  l_NN_.reserve(reserve);
  y_mid_N_.reserve(reserve);
  l_a2_.reserve(reserve);
  l_NN2_.reserve(reserve);
  y_mid_NN_.reserve(reserve);
  end_matches_.reserve(reserve);
  NavDiagnostics unused;
  enter(NavPhase::initializing, unused);
}

Navigator::~Navigator() = default;

std::unique_ptr<Navigator> Navigator::load(const std::filesystem::path& dir, const core::Intrinsics& camera,
                                           NavigatorOptions options, const map::RouteRequest& route) {
  map::LoadOptions lo;
  lo.camera = camera;
  lo.images = false;
  map::Map m = map::loadMap(dir, lo);
  // A single-route map is its own route view; anything else is planned first.
  if (!route.empty() || !map::isLinear(m) || map::routeNames(m).size() > 1) {
    map::RouteView view = map::routeView(m, route);
    auto navigator = std::make_unique<Navigator>(std::move(view.map), options);
    navigator->nodes_ = std::move(view.nodes);
    return navigator;
  }
  return std::make_unique<Navigator>(std::move(m), options);
}

void Navigator::restart() {
  NavDiagnostics unused;
  enter(NavPhase::initializing, unused);
  bridges_ = 0;
  bridges_regained_ = 0;
}

void Navigator::enter(NavPhase next, NavDiagnostics& d) {
  const bool was_driving = phase_ == NavPhase::following || phase_ == NavPhase::holding;
  switch (next) {
    case NavPhase::initializing:
    case NavPhase::lost:
      speed_.requestStop(control::StopMode::immediate);
      agreement_ = 0;
      pending_ = {};
      unusable_ = 0;
      last_usable_omega_ = 0.0;
      degenerate_s_ = 0.0;
      omega_avg_ = 0.0;
      in_end_zone_ = false;
      arrived_frames_ = 0;
      end_scale_ = 0.0;
      end_reason_ = EndReason::none;
      break;
    case NavPhase::following:
      if (!was_driving) {
        // From a stopped phase or a bridge: v ramps up again from where it is.
        speed_.resume();
        unusable_ = 0;
        degenerate_s_ = 0.0;
        in_end_zone_ = false;
        arrived_frames_ = 0;
        end_scale_ = 0.0;
      }
      break;
    case NavPhase::holding:
      degenerate_s_ = 0.0;
      break;
    case NavPhase::bridging:
      speed_.requestStop(control::StopMode::immediate);
      agreement_ = 0;
      pending_ = {};
      bridge_s_ = 0.0;
      bridge_rad_ = 0.0;
      ++bridges_;
      break;
    case NavPhase::end_of_map:
      speed_.requestStop(control::StopMode::ramp);
      break;
  }
  phase_ = next;
  d.phase = next;
}

const NavStep& Navigator::feed(const cv::Mat& gray, core::Timestamp capture_time) {
  const core::Timestamp start = core::now();
  extractor_.extract(gray, features_);
  const NavStep& s = feed(features_, capture_time);
  step_.diag.processing_s = core::toSeconds(core::now() - start);
  return s;
}

bool Navigator::agreeOnPlacement(const map::InitialResult& r, NavDiagnostics& d) {
  d.initial_best = r.best;
  d.initial_matches = r.best_matches;
  if (!r.ok) {
    agreement_ = 0;
    return false;
  }
  const bool same = r.placement.I_P == pending_.I_P && r.placement.I_N == pending_.I_N;
  agreement_ = same ? agreement_ + 1 : 1;
  pending_ = r.placement;
  if (agreement_ < options_.initial_agreement) return false;
  localizer_.place(r.placement);
  agreement_ = 0;
  return true;
}

bool Navigator::endPassed(NavDiagnostics& d) {
  if (!(in_end_zone_ && end_scale_ > 0.0 && end_scale_ <= 1.0)) return false;
  // Lost after the view had reached the last key image's: the robot passed it.
  end_reason_ = EndReason::passed;
  enter(NavPhase::end_of_map, d);
  return true;
}

void Navigator::onLoss(NavDiagnostics& d) {
  const core::NavigationConfig& c = options_.navigation;
  if (endPassed(d)) return;
  const bool turning = speed_.turning() && std::abs(omega_avg_) >= 0.5 * options_.control.turn_omega;
  if (c.bridge_rad <= 0.0 || c.bridge_s <= 0.0 || !turning) {
    enter(NavPhase::lost, d);
    return;
  }
  // The taught turn from I_P over the bridge's window (see the file comment).
  const map::Placement& at = localizer_.placement();
  const int ahead = std::min(at.I_P + c.bridge_keys, route_.last());
  const double taught = route_.turn(at.I_P, ahead);
  d.bridge_taught_rad = taught;
  if (std::abs(taught) < kMinBridgeTurn || taught * omega_avg_ <= 0.0) {
    d.bridge_refused = true;
    enter(NavPhase::lost, d);
    return;
  }
  bridge_from_ = at;
  bridge_omega_ = std::copysign(std::abs(omega_avg_), taught);
  bridge_limit_rad_ = std::min(c.bridge_rad, std::abs(taught));
  bridge_taught_rad_ = taught;
  enter(NavPhase::bridging, d);
}

void Navigator::bridge(const features::Features& I_a, double dt, NavDiagnostics& d) {
  const core::NavigationConfig& c = options_.navigation;
  bridge_s_ += dt;
  bridge_rad_ += std::abs(bridge_omega_) * dt;
  if (bridge_s_ > c.bridge_s || bridge_rad_ > bridge_limit_rad_) {
    enter(NavPhase::lost, d);
    return;
  }
  if (agreeOnPlacement(localizer_.initialWithin(I_a, bridge_from_.I_P - 1, bridge_from_.I_P + c.bridge_keys), d)) {
    ++bridges_regained_;
    enter(NavPhase::following, d);
  }
}

double Navigator::heldOmega() const {
  const double tau = options_.degenerate_decay_s;
  return tau > 0.0 ? last_usable_omega_ * std::exp(-degenerate_s_ / tau) : last_usable_omega_;
}

bool Navigator::endOfRoute(const features::Features& I_a, const map::Placement& used, double dt, NavDiagnostics& d) {
  const core::NavigationConfig& c = options_.navigation;
  const bool metres = route_.known() && route_.unit() == map::Route::Unit::metres;
  // Without distances or times in the map, only "I_N is the last key image" is known.
  const double remaining = route_.known()              ? route_.remaining(used.I_N)
                           : used.I_N == route_.last() ? 0.0
                                                       : std::numeric_limits<double>::infinity();
  d.end_remaining = route_.known() ? remaining : -1.0;
  d.end_metres = metres;
  d.end_scale = end_scale_;
  if (!c.end_approach || c.end_slow_m <= 0.0) {
    // The paper's end: the switcher's end_of_map once I_N is the last key image.
    speed_.limitSpeed(std::numeric_limits<double>::infinity());
    d.speed_limit = speed_.speedLimit();
    return false;
  }
  // The slow zone in the route's unit: metres, or the seconds the straight speed needs.
  const double v_max = options_.control.v_straight;
  const double zone = metres ? c.end_slow_m : c.end_slow_m / std::max(v_max, 1e-3);
  if (remaining > zone) {
    speed_.limitSpeed(std::numeric_limits<double>::infinity());
    d.speed_limit = speed_.speedLimit();
    in_end_zone_ = false;
    arrived_frames_ = 0;
    end_scale_ = 0.0;
    return false;
  }
  const double v_end = std::min(c.end_speed, v_max);
  speed_.limitSpeed(v_end + (v_max - v_end) * std::clamp(remaining / zone, 0.0, 1.0));
  d.speed_limit = speed_.speedLimit();
  if (!in_end_zone_) {
    in_end_zone_ = true;
    end_driven_m_ = 0.0;
    end_bound_m_ = metres ? route_.remaining(used.I_P) : 0.0;
  }
  // What the robot was sent (noteSentSpeed), when the stages behind the navigator say.
  const double v_commanded = std::abs(speed_.v());
  end_driven_m_ += (sent_v_ >= 0.0 ? std::min(v_commanded, sent_v_) : v_commanded) * dt;
  // The view against the last key image's. The ambiguous matches are kept here: viewScale
  // compares heights, which a row of identical objects side by side shares, and an end wall
  // of identical lockers leaves little else (measured: with them dropped, viewScale had too
  // few lines on most frames of the lockers world's last 0.3 m).
  const features::Features& last = map_->key(route_.last()).features;
  end_matcher_.match2(I_a, last, end_matches_);
  if (const std::optional<double> s = map::viewScale(I_a, last, end_matches_, 4, kArrivalQuantile)) {
    end_scale_ = *s;
    arrived_frames_ = *s <= 1.0 ? arrived_frames_ + 1 : 0;
  }
  d.end_scale = end_scale_;
  if (arrived_frames_ >= kArrivalFrames) {
    end_reason_ = EndReason::arrived;
  } else if (metres && end_driven_m_ > end_bound_m_) {
    end_reason_ = EndReason::distance;
  } else {
    return false;
  }
  enter(NavPhase::end_of_map, d);
  return true;
}

void Navigator::control(const features::Features& I_a, const map::Placement& used, NavDiagnostics& d) {
  const std::span<const map::ControlTriplet> triplets = localizer_.triplets();
  const features::Features& N = map_->key(used.I_N).features;
  control::IbvsResult r;
  const std::size_t min_three_view =
      std::max(law_.params().min_lines, static_cast<std::size_t>(std::max(options_.control.min_three_view_lines, 0)));
  if (used.I_NN >= 0 && triplets.size() >= min_three_view) {
    // eq. (14) over the lines matched in I_a, I_N and I_NN.
    const features::Features& NN = map_->key(used.I_NN).features;
    l_a_.clear();
    l_N_.clear();
    l_NN_.clear();
    y_mid_N_.clear();
    for (const map::ControlTriplet& t : triplets) {
      const features::Segment& a = I_a.segments[static_cast<std::size_t>(t.a)];
      const features::Segment& n = N.segments[static_cast<std::size_t>(t.N)];
      const features::Segment& nn = NN.segments[static_cast<std::size_t>(t.NN)];
      l_a_.push_back({a.rho, a.theta});
      l_N_.push_back({n.rho, n.theta});
      l_NN_.push_back({nn.rho, nn.theta});
      y_mid_N_.push_back(0.5 * (n.an.y + n.bn.y));
    }
    r = law_.compute(l_a_, l_N_, l_NN_, y_mid_N_);
    d.three_view = true;
  }
  if (!r.usable()) {
    // eq. (13) on I_N alone, when I_NN shares too few lines with I_a or their law failed.
    twoViewLines(I_a, N, localizer_.matchesN(), l_a_, l_N_, y_mid_N_);
    r = law_.compute(l_a_, l_N_, {}, y_mid_N_);
    d.three_view = false;
    const double w = options_.control.two_view_h2;
    if (w > 0.0 && r.usable() && used.I_NN >= 0 && localizer_.matchesNN().size() >= law_.params().min_lines) {
      // The look-ahead of eq. (14) kept in the fallback: eq. (13) on I_NN's own two-view
      // matches, weighted by two_view_h2 (see core::ControlConfig).
      twoViewLines(I_a, map_->key(used.I_NN).features, localizer_.matchesNN(), l_a2_, l_NN2_, y_mid_NN_);
      const control::IbvsResult r2 = law_.compute(l_a2_, l_NN2_, {}, y_mid_NN_);
      if (r2.usable()) {
        d.omega_NN = r2.omega;
        d.two_view_NN = true;
        r.omega = (1.0 - w) * r.omega + w * r2.omega;
      }
    }
  }
  d.ibvs = r.status;
  d.control_lines = static_cast<int>(r.lines_used);
  d.rejected_lines = static_cast<int>(r.lines_rejected);
  d.X_a = r.X_a;
  d.X_N = r.X_N;
  d.X_NN = d.three_view ? r.X_NN : 0.0;
  d.J_a = r.J_a;
  d.error = r.error;
  d.e_lat = r.e_lat;
  d.lateral_lines = static_cast<int>(r.lateral_lines);
  d.omega_law = r.omega;
}

double Navigator::follow(const features::Features& I_a, double dt, NavDiagnostics& d) {
  const map::SuccessiveResult r = localizer_.successive(I_a);
  followed_ = true;
  d.counts = r.counts;
  d.decision = r.decision;
  d.reverted = r.reverted;
  d.ambiguous = r.ambiguous;
  d.I_P = r.used.I_P;
  d.I_N = r.used.I_N;
  d.I_NN = r.used.I_NN;
  if (endOfRoute(I_a, r.used, dt, d)) return 0.0;
  switch (r.decision) {
    case map::SwitchDecision::end_of_map:
      end_reason_ = EndReason::last_key;
      enter(NavPhase::end_of_map, d);
      return 0.0;
    case map::SwitchDecision::lost:
      onLoss(d);
      return 0.0;
    case map::SwitchDecision::switch_next:
      d.switched = true;
      break;
    case map::SwitchDecision::stay:
    case map::SwitchDecision::revert:
      break;
  }
  control(I_a, r.used, d);
  double omega = 0.0;
  if (d.ibvs == control::IbvsStatus::ok || d.ibvs == control::IbvsStatus::guarded) {
    if (phase_ == NavPhase::holding) enter(NavPhase::following, d);
    omega = d.omega_law;
    last_usable_omega_ = omega;
    if (dt > 0.0) omega_avg_ += (omega - omega_avg_) * std::min(1.0, dt / kOmegaAverage_s);
    unusable_ = 0;
    if (speed_.stopRequested()) speed_.resume();
    return omega;
  }
  if (d.ibvs == control::IbvsStatus::degenerate) {
    if (phase_ == NavPhase::following) enter(NavPhase::holding, d);
    if ((degenerate_s_ += dt) <= options_.degenerate_hold_s) {
      // Localized, but this view cannot steer: drive on with the last usable omega for a
      // bounded time (see NavigatorOptions::degenerate_hold_s).
      return heldOmega();
    }
  }
  if (++unusable_ >= options_.navigation.lost_after_frames) {
    // No usable law for this long: as lost as too few matches (never bridged).
    if (!endPassed(d)) enter(NavPhase::lost, d);
    return 0.0;
  }
  if (d.ibvs == control::IbvsStatus::degenerate) {
    // Slow down on the last usable omega: bounded by lost_after_frames above.
    speed_.requestStop(control::StopMode::ramp);
    return heldOmega();
  }
  speed_.requestStop(d.ibvs == control::IbvsStatus::too_few_lines ? control::StopMode::ramp
                                                                  : control::StopMode::immediate);
  return 0.0;
}

const NavStep& Navigator::feed(const features::Features& I_a, core::Timestamp capture_time) {
  const core::Timestamp start = core::now();
  double dt = 0.0;
  if (last_capture_) dt = core::toSeconds(capture_time - *last_capture_);
  last_capture_ = capture_time;
  followed_ = false;

  NavDiagnostics d;
  d.frame = frames_++;
  d.lines = static_cast<int>(I_a.size());
  d.phase = phase_;
  double omega = 0.0;

  if (phase_ == NavPhase::initializing || phase_ == NavPhase::lost) {
    if (agreeOnPlacement(localizer_.initial(I_a), d)) enter(NavPhase::following, d);
  } else if (phase_ == NavPhase::bridging) {
    bridge(I_a, dt, d);
  }
  if (phase_ == NavPhase::following || phase_ == NavPhase::holding) {
    omega = follow(I_a, dt, d);
  } else {
    const map::Placement& p = localizer_.placement();
    d.I_P = p.I_P;
    d.I_N = p.I_N;
    d.I_NN = p.I_NN;
  }
  const bool bridging = phase_ == NavPhase::bridging;
  if (bridging) {
    d.bridging = true;
    d.bridge_s = bridge_s_;
    d.bridge_rad = bridge_rad_;
    d.bridge_taught_rad = bridge_taught_rad_;
  }
  d.phase = phase_;
  d.state = stateOf(phase_);
  d.bridges = bridges_;
  d.bridges_regained = bridges_regained_;
  d.end_reason = end_reason_;
  if (d.speed_limit == 0.0) d.speed_limit = speed_.speedLimit();  // frames that did not follow
  step_.command = speed_.update(bridging ? bridge_omega_ : omega, dt);
  if (bridging) {
    // Rotation in place (see the file comment); the stop request keeps v at 0.
    const double limit = speed_.params().max_omega;
    step_.command.v = 0.0;
    step_.command.omega = std::clamp(bridge_omega_, -limit, limit);
  }
  d.command = step_.command;
  d.processing_s = core::toSeconds(core::now() - start);
  step_.diag = d;
  return step_;
}

}  // namespace linenav
