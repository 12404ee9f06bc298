// The repeat phase per frame; see navigator.hpp.
#include "linenav/pipeline/map/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "linenav/pipeline/map/map_store.hpp"

namespace linenav {

const char* toString(NavState s) noexcept {
  switch (s) {
    case NavState::initializing: return "initializing";
    case NavState::navigating: return "navigating";
    case NavState::lost: return "lost";
    case NavState::end_of_map: return "end_of_map";
  }
  return "unknown";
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
      extractor_(map_->intrinsics(), extractorFor(*map_, options.extractor)),
      localizer_(*map_, localizerParams(options)),
      law_(control::IbvsParams::fromConfig(options.control)),
      speed_(control::SpeedProfileParams::fromConfig(options.control)) {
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
  speed_.requestStop(control::StopMode::immediate);
}

Navigator::~Navigator() = default;

std::unique_ptr<Navigator> Navigator::load(const std::filesystem::path& dir, const core::Intrinsics& camera,
                                           NavigatorOptions options) {
  map::LoadOptions lo;
  lo.camera = camera;
  lo.images = false;
  return std::make_unique<Navigator>(map::loadMap(dir, lo), options);
}

void Navigator::restart() {
  state_ = NavState::initializing;
  agreement_ = 0;
  pending_ = {};
  degenerate_s_ = 0.0;
  omega_avg_ = 0.0;
  bridging_ = false;
  bridges_ = 0;
  bridges_regained_ = 0;
  speed_.requestStop(control::StopMode::immediate);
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
  speed_.resume();
  return true;
}

void Navigator::localizeInitially(const features::Features& I_a, NavDiagnostics& d) {
  if (agreeOnPlacement(localizer_.initial(I_a), d)) state_ = NavState::navigating;
}

void Navigator::becomeLost() {
  state_ = NavState::lost;
  unusable_ = 0;
  last_usable_omega_ = 0.0;
  degenerate_s_ = 0.0;
  omega_avg_ = 0.0;
  bridging_ = false;
  agreement_ = 0;
  speed_.requestStop(control::StopMode::immediate);
}

bool Navigator::startBridge() {
  const core::NavigationConfig& c = options_.navigation;
  if (c.bridge_rad <= 0.0 || c.bridge_s <= 0.0 || !speed_.turning() ||
      !(std::abs(omega_avg_) >= 0.5 * options_.control.turn_omega)) {
    return false;
  }
  bridging_ = true;
  bridge_from_ = localizer_.placement();
  bridge_omega_ = omega_avg_;
  bridge_s_ = 0.0;
  bridge_rad_ = 0.0;
  agreement_ = 0;
  pending_ = {};
  ++bridges_;
  speed_.requestStop(control::StopMode::immediate);
  return true;
}

void Navigator::bridge(const features::Features& I_a, double dt, NavDiagnostics& d) {
  const core::NavigationConfig& c = options_.navigation;
  bridge_s_ += dt;
  bridge_rad_ += std::abs(bridge_omega_) * dt;
  if (bridge_s_ > c.bridge_s || bridge_rad_ > c.bridge_rad) {
    becomeLost();
    return;
  }
  if (agreeOnPlacement(localizer_.initialWithin(I_a, bridge_from_.I_P - 1, bridge_from_.I_P + c.bridge_keys), d)) {
    bridging_ = false;
    ++bridges_regained_;
  }
}

double Navigator::heldOmega() const {
  const double tau = options_.degenerate_decay_s;
  return tau > 0.0 ? last_usable_omega_ * std::exp(-degenerate_s_ / tau) : last_usable_omega_;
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

const NavStep& Navigator::feed(const features::Features& I_a, core::Timestamp capture_time) {
  const core::Timestamp start = core::now();
  double dt = 0.0;
  if (last_capture_) dt = core::toSeconds(capture_time - *last_capture_);
  last_capture_ = capture_time;

  NavDiagnostics d;
  d.frame = frames_++;
  d.lines = static_cast<int>(I_a.size());
  double omega = 0.0;

  if (state_ == NavState::initializing || state_ == NavState::lost) {
    localizeInitially(I_a, d);
  }
  if (state_ == NavState::navigating && !bridging_) {
    const map::SuccessiveResult r = localizer_.successive(I_a);
    d.counts = r.counts;
    d.decision = r.decision;
    d.I_P = r.used.I_P;
    d.I_N = r.used.I_N;
    d.I_NN = r.used.I_NN;
    switch (r.decision) {
      case map::SwitchDecision::end_of_map:
        state_ = NavState::end_of_map;
        speed_.requestStop(control::StopMode::ramp);
        break;
      case map::SwitchDecision::lost:
        if (startBridge()) {
          d.bridging = true;
        } else {
          becomeLost();
        }
        break;
      case map::SwitchDecision::switch_next:
        d.switched = true;
        [[fallthrough]];
      case map::SwitchDecision::stay:
        control(I_a, r.used, d);
        if (d.ibvs == control::IbvsStatus::ok || d.ibvs == control::IbvsStatus::guarded) {
          omega = d.omega_law;
          last_usable_omega_ = omega;
          if (dt > 0.0) omega_avg_ += (omega - omega_avg_) * std::min(1.0, dt / kOmegaAverage_s);
          unusable_ = 0;
          degenerate_s_ = 0.0;
          if (speed_.stopRequested()) speed_.resume();
        } else if (d.ibvs == control::IbvsStatus::degenerate && (degenerate_s_ += dt) <= options_.degenerate_hold_s) {
          // Localized, but this view cannot steer: drive on with the last usable omega for
          // a bounded time (see NavigatorOptions::degenerate_hold_s).
          omega = heldOmega();
        } else if (++unusable_ >= options_.navigation.lost_after_frames) {
          // No usable law for this long: as lost as too few matches.
          becomeLost();
        } else if (d.ibvs == control::IbvsStatus::degenerate) {
          // Slow down on the last usable omega: bounded by lost_after_frames above.
          omega = heldOmega();
          speed_.requestStop(control::StopMode::ramp);
        } else {
          speed_.requestStop(d.ibvs == control::IbvsStatus::too_few_lines ? control::StopMode::ramp
                                                                           : control::StopMode::immediate);
        }
        break;
    }
  } else {
    if (state_ == NavState::navigating) {
      bridge(I_a, dt, d);
      d.bridging = bridging_;
      d.bridge_s = bridge_s_;
      d.bridge_rad = bridge_rad_;
    }
    const map::Placement& p = localizer_.placement();
    d.I_P = p.I_P;
    d.I_N = p.I_N;
    d.I_NN = p.I_NN;
  }
  d.state = state_;
  d.bridges = bridges_;
  d.bridges_regained = bridges_regained_;
  step_.command = speed_.update(bridging_ ? bridge_omega_ : omega, dt);
  if (bridging_) {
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
