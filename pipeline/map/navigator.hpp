// SPDX-License-Identifier: MIT
// linenav::Navigator: the repeat phase of teach and repeat behind one call per frame.
//
// Load a map, feed frames (8-bit gray, of the map's intrinsics' size, with their capture
// time; raw camera frames: when the intrinsics carry distortion the extractor undistorts the
// image itself, features/undistort.hpp), get (v, omega) and a diagnostic record. Per frame:
//   1. lines of I_a are extracted (or passed in by a separate extraction stage);
//   2. localization (Sec. II-D): initial (all key images) until placed, then successive
//      (I_P, I_N, I_NN) with map::KeySwitcher deciding switch / end of map / lost;
//   3. omega from control::IbvsLaw over the lines matched in I_a, I_N and I_NN (eq. 14),
//      lines inconsistent with the majority left out (control.outlier_k); when fewer than
//      control.min_three_view_lines lines reach I_NN, eq. (13) on I_N's two-view matches,
//      blended with eq. (13) on I_NN's own two-view matches by control.two_view_h2 (the
//      look-ahead of eq. 14, which the robot needs in turns: without it, with furniture
//      moved in the simulated room, it lagged a key image, drove straight through the
//      second turn and lost the view); v from control::SpeedProfile (turn detection from
//      |omega|, ramps), limited before the end of the route.
//
// The phases (NavPhase), one transition function (Navigator::enter) and what each entry
// resets; NavState, the public summary, is initializing / navigating (following, holding,
// bridging) / lost / end_of_map:
//
//   phase         robot                      leaves for                      on
//   initializing  stopped; initial           following                       placed (initial_agreement frames agree)
//                 localization, whole map
//   following     v from the speed profile,  holding                         a degenerate J_a
//                 omega from the law         bridging                        a loss while turning, the map agreeing
//                                            lost                            a loss otherwise; lost_after_frames
//                                            without a law end_of_map                      the end (below)
//   holding       the last usable omega,     following                       a usable law
//                 decaying, for up to        lost, end_of_map, bridging      as following
//                 degenerate_hold_s, then
//                 slowing down
//   bridging      v = 0, rotating in place   following                       placed within the bridge's window
//                 in the taught turn's       lost                            its angle or time bound
//                 direction
//   lost          stopped; initial           following                       placed
//                 localization, whole map
//   end_of_map    ramped to a stop; stays    initializing                    restart()
//   any           -                          initializing                    restart()
//
// Entering initializing or lost stops the robot at once and clears everything learned while
// driving (placement agreement, the unusable and degenerate counters, the averaged omega, the
// end approach); entering following from a stopped phase resumes the speed profile and clears
// the driving counters; entering holding starts the hold's clock; entering bridging starts
// its bounds; entering end_of_map requests a ramped stop. restart() also clears the bridge
// counts of the diagnostic record.
//
// The end of the route (navigation.end_approach; the paper stops once I_N is the last key
// image, which leaves the robot up to a key image spacing short of the taught end, and a map
// whose teach slowed down at the end carries many near-identical key images there that the
// robot may still be switching through at full speed when it reaches the end):
//   - the speed is limited by the taught distance from I_N to the last key image
//     (map::Route: the teach odometry's arc length, or the capture times when the map has no
//     poses): end_speed + (v_straight - end_speed) * remaining / end_slow_m below end_slow_m;
//   - within end_slow_m of the end (remaining from I_N) every frame is also matched with the
//     last key image, and map::viewScale measures how much larger that key image shows the
//     scene than I_a: > 1 while the robot is short of the place it was taken at, 1 there.
//     Two measured frames at <= 1 (the upper quartile of the lines' ratios, not their median:
//     tiled floors alias, navigator.cpp kArrivalQuantile; frames without enough lines to
//     measure leave the count)
//     are the arrival: end_of_map. That holds however many key images lie before the last
//     one, and the lines it uses (near horizontal, away from the horizon, compared by
//     elevation) do not care which of a row of identical lockers they were matched to, since
//     look-alikes side by side share their height: this comparison keeps the ambiguous
//     matches;
//   - when the map has taught distances, the distance commanded since entering that zone is
//     bounded by the taught distance from the I_P of that moment to the end: beyond it the
//     robot stops as at the end (end_reason distance) even if the view never said so (the
//     distance commanded to the robot: noteSentSpeed);
//   - a loss of localization (or of the law) within that zone once the scale reached 1 (the
//     robot passed the last key image's view, e.g. facing the end wall too closely to match)
//     is the end too (end_reason passed);
//   - a map without distances or times (all capture times 0) only knows its key image order:
//     the zone is then the last segment (I_N the last key image), without the slow-down.
//
// Losses (too few matches for lost_after_frames frames): immediate stop, then initial
// localization runs again on every frame; once it succeeds the robot resumes (v ramps up
// from 0). A loss while turning (the speed profile in its turn state, the averaged omega of
// the last second at least half of turn_omega) is first bridged, when navigation.bridge_rad
// > 0 and the map agrees: the taught turn from I_P over the bridge's window (bridge_keys key
// images, map::Route::turn: the teach odometry, or the lines' rotation between key images)
// must be a turn (at least kMinBridgeTurn) in the direction of that averaged omega; if the map
// shows no turn or the other direction, the robot stops as lost instead (the averaged omega
// is what the law commanded, and in front of a row of identical lockers it commanded the
// wrong way: a bridge on it faced the robot into the corner). The bridge: v = 0 at once, the
// robot rotates in place at the averaged omega's rate in the taught direction, for at most
// min(bridge_rad, |taught turn|) and bridge_s, and every frame re-localizes over the key
// images I_P - 1 .. I_P + bridge_keys (initial localization within that window, with the
// same agreement rule); once that succeeds the robot is placed there and resumes. Why it is
// safe: the robot does not translate during a bridge, the rotation is bounded in angle and
// time and follows the taught turn, and the diagnostic record counts it (bridging, bridge_s,
// bridge_rad, bridges). Why: in a bare corridor corner the robot turns nearly in place past a
// blank wall, and the few lines it sees may drop below min_matches for a second (measured
// in the simulated corridor with motion blur and noise: matches reached 0 at the first
// corner, the robot stopped facing the wall and stayed lost), while a few tenths of a radian
// further the view of the next corridor leg matches again.
//
// No usable control law, on I_N and I_NN and on I_N alone: with a degenerate J_a (enough
// lines, all of them nearly useless for steering, e.g. a view of horizontal edges) the robot
// first drives on (holding) with the last usable omega, decaying with degenerate_decay_s,
// and its speed for up to degenerate_hold_s, because localization itself is sound and
// stopping would freeze the robot in front of the very view that cannot steer it (measured
// in the simulated room: a robot stopped there, re-localized, found the same view and
// stopped again, for good); after that, or with too few lines, v ramps down (omega = 0 with
// too few lines, the decaying held omega when degenerate) and lost_after_frames such frames
// in a row (a third of a second at 30 fps) count as lost localization and stop the robot.
//
// Repeated textures: the localizer leaves out ambiguous matches (navigation.ambiguity_ratio,
// matching::dropAmbiguous) and takes back a switch whose new I_N's matches collapse
// (navigation.switch_trial_frames, map::KeySwitcher); the frame of such a revert steers on
// the key images before the switch.
//
// Before initial localization succeeds the command is (0, 0).
//
// Threads: one thread calls feed(). After the first frames the per-frame path reuses its
// buffers (features, matches, line arrays); OpenCV's line detector may still allocate.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "linenav/control/ibvs_law.hpp"
#include "linenav/control/speed_profile.hpp"
#include "linenav/core/clock.hpp"
#include "linenav/core/config.hpp"
#include "linenav/core/nav_state.hpp"
#include "linenav/core/types.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/map.hpp"
#include "linenav/pipeline/map/route.hpp"
#include "linenav/pipeline/map/route_planner.hpp"

namespace linenav {

struct NavigatorOptions {
  core::NavigationConfig navigation;
  core::ControlConfig control;
  features::ExtractorOptions extractor;
  matching::Match2Options match;
  // Frames in a row initial localization must agree on the same (I_P, I_N) before the
  // robot moves; 1 trusts a single frame as the paper does.
  int initial_agreement = 2;
  // Seconds in a row a degenerate J_a is driven through on the last usable omega before the
  // robot slows down and counts the frames towards lost (0: slow down at once).
  double degenerate_hold_s = 2.0;
  // Time constant (s) the held omega decays to 0 with during that hold; 0 = held as is. Why:
  // a view that cannot steer often follows a frame whose omega was a peak (a key switch, a
  // corner's end), and a full second of it without feedback swung the heading 0.3 rad past
  // the path in the simulated corridor under blur, where the next views no longer matched.
  double degenerate_decay_s = 0.5;

  // The sections as they are, and initial_agreement, degenerate_hold_s and degenerate_decay_s
  // from the navigation section's keys of the same names (the Navigator reads the fields
  // here, not navigation's copies).
  [[nodiscard]] static NavigatorOptions fromConfig(const core::DaemonConfig& c);
};

// initializing / navigating / lost / end_of_map (core/nav_state.hpp: the status reports it).
using NavState = core::NavState;

// The Navigator's explicit state (see the table in the file comment).
enum class NavPhase : std::uint8_t {
  initializing,
  following,
  holding,   // a degenerate J_a: the last usable omega, bounded
  bridging,  // a loss in a turn: rotating in place in the taught direction
  lost,
  end_of_map,
};
[[nodiscard]] const char* toString(NavPhase p) noexcept;
[[nodiscard]] NavState stateOf(NavPhase p) noexcept;

// Why the route ended (NavDiagnostics::end_reason).
enum class EndReason : std::uint8_t {
  none,
  last_key,  // I_N is the last key image (the paper; navigation.end_approach = false)
  arrived,   // the view reached the last key image's (map::viewScale <= 1)
  distance,  // the commanded distance reached the taught distance left
  passed,    // localization lost after the view had reached the last key image's
};
[[nodiscard]] const char* toString(EndReason r) noexcept;

struct NavDiagnostics {
  std::uint64_t frame = 0;
  NavState state = NavState::initializing;
  NavPhase phase = NavPhase::initializing;
  int lines = 0;  // segments detected in I_a
  int I_P = -1;
  int I_N = -1;
  int I_NN = -1;
  map::MatchCounts counts;
  int initial_best = -1;     // key image with most matches in the last initial localization
  int initial_matches = 0;
  map::SwitchDecision decision = map::SwitchDecision::stay;
  bool switched = false;
  bool reverted = false;  // the last switch was taken back (navigation.switch_trial_frames)
  int ambiguous = 0;      // matches left out as ambiguous (navigation.ambiguity_ratio)
  control::IbvsStatus ibvs = control::IbvsStatus::too_few_lines;
  int control_lines = 0;     // lines the law was computed from
  int rejected_lines = 0;    // left out as inconsistent with the majority (control.outlier_k)
  bool three_view = false;   // eq. (14) over (I_a, I_N, I_NN); false = eq. (13) on I_N
  bool two_view_NN = false;  // the eq. (13) fallback was blended with I_NN's own (two_view_h2)
  double omega_NN = 0.0;     // that I_NN law's omega (when two_view_NN)
  double X_a = 0.0;
  double X_N = 0.0;
  double X_NN = 0.0;
  double J_a = 0.0;
  double error = 0.0;      // the law's error term, h1 (X_a - X_N) + h2 (X_a - X_NN) (eq. 14)
  double e_lat = 0.0;      // the law's lateral error (control/ibvs_law.hpp), rad
  int lateral_lines = 0;   // lines e_lat came from (0: no lateral term)
  double omega_law = 0.0;  // the law's omega before the speed profile
  bool bridging = false;      // rotating in place through a loss in a turn (navigation.bridge_*)
  double bridge_s = 0.0;      // time in the current bridge
  double bridge_rad = 0.0;    // angle turned in it
  int bridges = 0;            // bridges started since construction (or restart())
  int bridges_regained = 0;   // of those, ended by re-localization
  double bridge_taught_rad = 0.0;  // the map's turn over the bridge's window (at its start)
  bool bridge_refused = false;     // a loss in a turn stopped the robot: the map disagreed
  double end_remaining = 0.0;      // taught distance (m) or time (s) from I_N to the last key image; -1: unknown
  bool end_metres = false;         // end_remaining in metres (the map has taught distances)
  double speed_limit = 0.0;        // the end's speed limit (m/s), +inf when none
  double end_scale = 0.0;          // map::viewScale of the last key image against I_a (0: unmeasured)
  EndReason end_reason = EndReason::none;
  core::VelocityCommand command;
  double processing_s = 0.0;  // time spent in feed()
};

struct NavStep {
  core::VelocityCommand command;
  NavDiagnostics diag;
};

// The lines of a frame matched with the key images it was compared with: segment indices,
// a into the frame's features and b into I_N's or I_NN's (two-view), and the lines matched in
// both (three-view, what eq. 14 steers on). For the live view (pipeline/runtime/live_view).
struct NavMatches {
  std::span<const matching::Match> N;
  std::span<const matching::Match> NN;
  std::span<const map::ControlTriplet> triplets;
};

class Navigator {
 public:
  // Throws std::invalid_argument for a map with fewer than two key images, bad options, or a
  // map that branches (a map of several routes is followed along one planned route: its
  // linear view, map/route_planner.hpp).
  explicit Navigator(map::Map map, NavigatorOptions options = {});
  // Loads and validates a map; throws map::MapError when it was built for other intrinsics.
  // The Navigator follows the route view of `route` (map/route_planner.hpp; an empty request:
  // the map's first route, i.e. the whole map when it holds one); planning errors are
  // map::MapError naming the unknown route or key image.
  [[nodiscard]] static std::unique_ptr<Navigator> load(const std::filesystem::path& dir, const core::Intrinsics& camera,
                                                       NavigatorOptions options = {},
                                                       const map::RouteRequest& route = {});
  ~Navigator();
  Navigator(const Navigator&) = delete;
  Navigator& operator=(const Navigator&) = delete;

  // One frame. The reference stays valid until the next call.
  const NavStep& feed(const cv::Mat& gray, core::Timestamp capture_time);
  // The same with the lines already extracted (features of the map's intrinsics).
  const NavStep& feed(const features::Features& I_a, core::Timestamp capture_time);

  // Back to initial localization, stopped (e.g. after the robot was moved by hand).
  void restart();

  // The forward speed the robot was last sent, after the stages behind the navigator (the
  // obstacle governor, the watchdog's hold) lowered the navigator's command; the caller that
  // sends the commands reports it before each feed() (RepeatPipeline). The end approach's
  // distance bound counts the distance commanded to the robot, the smaller of this and the
  // navigator's own speed: held for a person within end_slow_m of the end, the robot stands
  // while the navigator's own command would run the bound out and end the route short.
  // Never called (or negative): the robot is sent the navigator's command.
  void noteSentSpeed(double v) noexcept { sent_v_ = v; }

  [[nodiscard]] const map::Map& map() const noexcept { return *map_; }
  [[nodiscard]] NavState state() const noexcept { return stateOf(phase_); }
  [[nodiscard]] NavPhase phase() const noexcept { return phase_; }
  [[nodiscard]] const map::Route& route() const noexcept { return route_; }
  // Which taught route the Navigator follows, for status: the route names along its key
  // images' edges, " > " where the plan changes route ("main > arm1"); "main" for a map of
  // one teach.
  [[nodiscard]] const std::string& routeName() const noexcept { return route_name_; }
  // The map key image (graph node) of key image i of the route followed (the route view's
  // nodes when load() planned one, else i); -1 for an index outside it.
  [[nodiscard]] int node(int i) const noexcept {
    return i >= 0 && static_cast<std::size_t>(i) < nodes_.size() ? nodes_[static_cast<std::size_t>(i)] : -1;
  }
  [[nodiscard]] const NavStep& last() const noexcept { return step_; }
  [[nodiscard]] const NavigatorOptions& options() const noexcept { return options_; }
  // Of the last feed(), valid until the next: its matches with I_N and I_NN (the diagnostic
  // record's I_N, I_NN); empty when it was not compared with them (initial localization,
  // a bridge).
  [[nodiscard]] NavMatches lastMatches() const noexcept {
    if (!followed_) return {};
    return {localizer_.matchesN(), localizer_.matchesNN(), localizer_.triplets()};
  }

 private:
  // The one transition function: entry actions of `next` (see the file comment).
  void enter(NavPhase next, NavDiagnostics& d);
  // One frame of initial localization (over the whole map or a bridge's window): the robot is
  // placed, and true returned, once initial_agreement frames in a row agree on (I_P, I_N).
  bool agreeOnPlacement(const map::InitialResult& r, NavDiagnostics& d);
  // Successive localization, the end of the route, the law: following and holding.
  // Returns the law's omega to drive on.
  double follow(const features::Features& I_a, double dt, NavDiagnostics& d);
  // The end approach of one frame (see the file comment); true when the route ended.
  bool endOfRoute(const features::Features& I_a, const map::Placement& used, double dt, NavDiagnostics& d);
  // A loss reported by the switcher: the bridge, the end, or lost.
  void onLoss(NavDiagnostics& d);
  // A loss once the view had reached the last key image's is the end: true when it was.
  bool endPassed(NavDiagnostics& d);
  // One frame of a bridge: re-localization near the lost placement, the bounds.
  void bridge(const features::Features& I_a, double dt, NavDiagnostics& d);
  // The law on the lines this frame matched with the key images it was compared with.
  void control(const features::Features& I_a, const map::Placement& used, NavDiagnostics& d);
  // The omega driven on through a degenerate J_a (degenerate_hold_s, degenerate_decay_s).
  [[nodiscard]] double heldOmega() const;

  std::unique_ptr<map::Map> map_;  // stable address: the localizer refers to it
  std::vector<int> nodes_;         // node(): route view key image -> map key image
  std::string route_name_;
  NavigatorOptions options_;
  map::Route route_;
  features::Extractor extractor_;
  features::Features features_;
  map::Localizer localizer_;
  matching::Matcher end_matcher_;  // I_a against the last key image in the end zone
  std::vector<matching::Match> end_matches_;
  control::IbvsLaw law_;
  control::SpeedProfile speed_;
  NavPhase phase_ = NavPhase::initializing;
  NavStep step_;
  bool followed_ = false;  // the last feed() ran successive localization (lastMatches)
  std::uint64_t frames_ = 0;
  std::optional<core::Timestamp> last_capture_;
  // initializing, lost, bridging: placement agreement
  map::Placement pending_;  // initial localization candidate awaiting agreement
  int agreement_ = 0;
  // following, holding
  int unusable_ = 0;                // frames in a row without a usable control law
  double last_usable_omega_ = 0.0;  // held through a degenerate J_a
  double degenerate_s_ = 0.0;       // holding: time with a degenerate J_a since the last usable law
  double omega_avg_ = 0.0;          // usable omega averaged over about a second (the bridge's)
  bool in_end_zone_ = false;        // within end_slow_m of the end
  int arrived_frames_ = 0;          // frames in a row with viewScale <= 1
  double end_scale_ = 0.0;          // the last measured viewScale (0: none yet)
  double end_driven_m_ = 0.0;       // commanded distance since entering the end zone
  double sent_v_ = -1.0;            // noteSentSpeed(); < 0: unknown (the navigator's own)
  double end_bound_m_ = 0.0;        // the taught distance from that moment's I_P to the end
  // bridging
  map::Placement bridge_from_;      // the placement localization was lost at
  double bridge_omega_ = 0.0;
  double bridge_limit_rad_ = 0.0;  // min(bridge_rad, |taught turn|)
  double bridge_taught_rad_ = 0.0;
  double bridge_s_ = 0.0;
  double bridge_rad_ = 0.0;
  int bridges_ = 0;
  int bridges_regained_ = 0;
  EndReason end_reason_ = EndReason::none;
  std::vector<control::ImageLine> l_a_;
  std::vector<control::ImageLine> l_N_;
  std::vector<control::ImageLine> l_NN_;
  std::vector<double> y_mid_N_;  // normalized image y of I_N's segment midpoints
  std::vector<control::ImageLine> l_a2_;   // I_a's lines matched with I_NN (two-view look-ahead)
  std::vector<control::ImageLine> l_NN2_;
  std::vector<double> y_mid_NN_;
};

}  // namespace linenav
