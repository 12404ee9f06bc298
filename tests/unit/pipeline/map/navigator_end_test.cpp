// SPDX-License-Identifier: MIT
// The end of the route (issue 19 point 2) on crafted features: the scene of crafted_scene.hpp
// seen from further away or closer (every segment scaled about the principal point), key
// images with taught distances (KeyImage::arc_m). The robot slows down by the taught distance
// left, stops in end_of_map once the view reaches the last key image's however many key
// images lie before it, bounds the distance it drives there by the taught one, takes a loss
// after reaching that view for the end, and without end_approach stops as the paper does.
// Also map::Route and map::viewScale, which the end relies on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "crafted_scene.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/map/route.hpp"

namespace linenav {
namespace {

using test::at;
using test::Scene;

constexpr double kDt = 0.05;

// The scene of crafted_scene.hpp has its horizontal lines near the horizon; the end needs
// lines above and below it, as the floor's and the ceiling's: six more, 120-200 px from the
// principal point's row, each with its own descriptor.
features::Features withFloorAndCeiling(const Scene& s, features::Features f) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> byte(0, 255);
  const float rows[6] = {40.0F, 70.0F, 100.0F, 380.0F, 410.0F, 440.0F};
  cv::Mat d(static_cast<int>(f.size()) + 6, s.descriptors.cols, CV_8U);
  f.descriptors.copyTo(d.rowRange(0, static_cast<int>(f.size())));
  for (int i = 0; i < 6; ++i) {
    const float x0 = 60.0F + 70.0F * static_cast<float>(i);
    f.segments.push_back(features::makeSegment({x0, rows[i]}, {x0 + 150.0F, rows[i]}, s.K));
    for (int c = 0; c < d.cols; ++c)
      d.at<std::uint8_t>(static_cast<int>(f.size()) - 1, c) = static_cast<std::uint8_t>(byte(rng));
  }
  f.descriptors = d;
  return f;
}

// The view of segments first..last (and the floor's and ceiling's with `floor`) with every
// endpoint scaled by `scale` about the principal point: > 1 is the view from closer.
features::Features scaled(const Scene& s, double scale, int first = 0, int last = 24, bool floor = true) {
  features::Features f = s.view(first, last);
  if (floor) f = withFloorAndCeiling(s, std::move(f));
  const cv::Point2f c(static_cast<float>(s.K.cx), static_cast<float>(s.K.cy));
  for (features::Segment& seg : f.segments) {
    const auto k = static_cast<float>(scale);
    seg = features::makeSegment(c + k * (seg.a - c), c + k * (seg.b - c), s.K);
  }
  return f;
}

// `n` key images 0.2 m apart, key image j seen at scale 1 - 0.04 (n - 1 - j): the last one is
// the view at scale 1.
map::Map routeMap(const Scene& s, int n, bool arcs = true) {
  map::Map m(s.K, map::MapParams{});
  for (int j = 0; j < n; ++j) {
    map::KeyImage k;
    k.frame = j;
    k.time_s = 2.0 * j;
    if (arcs) k.arc_m = 0.2 * j;
    k.features = scaled(s, 1.0 - 0.04 * (n - 1 - j));
    m.appendKeyImage(std::move(k));
  }
  return m;
}

TEST(Route, ProgressIsTheTaughtDistanceOrElseTheTime) {
  const Scene s;
  const map::Route with_arcs(routeMap(s, 5));
  EXPECT_EQ(with_arcs.unit(), map::Route::Unit::metres);
  EXPECT_TRUE(with_arcs.known());
  EXPECT_NEAR(with_arcs.remaining(1), 0.6, 1e-12);
  const map::Route timed(routeMap(s, 5, false));
  EXPECT_EQ(timed.unit(), map::Route::Unit::seconds);
  EXPECT_NEAR(timed.remaining(1), 6.0, 1e-12);
  EXPECT_FALSE(map::Route(s.makeMap()).known()) << "no distances and all capture times 0";
}

TEST(Route, TheTurnComesFromThePosesOrElseFromTheLines) {
  const Scene s;
  map::Map m(s.K, map::MapParams{});
  const float shift[3] = {0.0F, 25.0F, 50.0F};  // vertical lines moving right: turning left
  for (int j = 0; j < 3; ++j) {
    map::KeyImage k;
    k.features = s.view(0, 24, shift[j]);
    m.appendKeyImage(std::move(k));
  }
  const map::Route lines(m);
  EXPECT_FALSE(lines.headingFromPoses());
  // 50 px at f = 500 near the image centre: about 0.1 rad to the left.
  EXPECT_NEAR(lines.turn(0, 2), 0.1, 0.02);
  EXPECT_GT(lines.turn(0, 1), 0.0);
  for (int j = 0; j < 3; ++j) m.key(j).pose = core::Pose2{0.0, 0.0, -0.3 * j};
  const map::Route poses(m);
  EXPECT_TRUE(poses.headingFromPoses());
  EXPECT_NEAR(poses.turn(0, 2), -0.6, 1e-12);
}

// An image scaled by k about the principal point (what driving towards a frontal plane does)
// scales each midpoint's elevation tangent y / sqrt(1 + x^2) by k sqrt(1 + x^2) / sqrt(1 +
// k^2 x^2): within a few percent of k near the centre, and exactly 1 at k = 1.
TEST(ViewScale, MeasuresHowMuchLargerTheSecondViewShowsTheScene) {
  const Scene s;
  for (double k : {0.8, 1.0, 1.15}) {
    const features::Features a = scaled(s, 1.0);
    const features::Features b = scaled(s, k);
    std::vector<matching::Match> m;
    for (int i = 0; i < 30; ++i) m.push_back({i, i, 0});
    const std::optional<double> v = map::viewScale(a, b, m);
    ASSERT_TRUE(v.has_value()) << k;
    EXPECT_NEAR(*v, k, 0.03);
    if (k == 1.0) {
      EXPECT_DOUBLE_EQ(*v, 1.0);
    } else {
      EXPECT_GT((*v - 1.0) * (k - 1.0), 0.0) << k;
    }
  }
  // The vertical lines alone say nothing about it.
  std::vector<matching::Match> vertical;
  for (int i = 0; i < 12; ++i) vertical.push_back({i, i, 0});
  EXPECT_FALSE(map::viewScale(scaled(s, 1.0), scaled(s, 1.1), vertical).has_value());
}

// Lines matched to look-alikes that show them at the same height wherever the robot is (a
// tiled floor aliasing): with four of the six floor and ceiling lines so, the median reads 1,
// the view "reached"; the upper quartile (the Navigator's arrival) still reads the 1.15 of
// the lines that are really closer.
TEST(ViewScale, AnUpperQuantileIsNotFooledByLinesThatDoNotScale) {
  const Scene s;
  // The vertical lines (which viewScale leaves out) and the six of the floor and ceiling.
  const features::Features a = scaled(s, 1.0, 0, 12);
  features::Features b = scaled(s, 1.15, 0, 12);
  const std::size_t floor0 = b.segments.size() - 6;  // the six lines withFloorAndCeiling added
  for (std::size_t i : {floor0, floor0 + 2, floor0 + 3, floor0 + 5}) b.segments[i] = a.segments[i];
  std::vector<matching::Match> m;
  for (int i = 0; i < static_cast<int>(a.segments.size()); ++i) m.push_back({i, i, 0});
  const std::optional<double> median = map::viewScale(a, b, m);
  const std::optional<double> upper = map::viewScale(a, b, m, 4, 0.75);
  ASSERT_TRUE(median && upper);
  EXPECT_DOUBLE_EQ(*median, 1.0);
  EXPECT_NEAR(*upper, 1.15, 0.03);
  EXPECT_DOUBLE_EQ(*map::viewScale(a, b, m, 4, 0.0), 1.0) << "the least ratio";
}

NavigatorOptions endOptions() {
  NavigatorOptions o;
  o.navigation.end_approach = true;
  o.navigation.end_slow_m = 1.0;
  o.navigation.end_speed = 0.05;
  return o;
}

TEST(NavigatorEnd, SlowsDownByTheTaughtDistanceLeftAndStopsAtTheLastKeyImagesView) {
  const Scene s;
  const NavigatorOptions o = endOptions();
  Navigator nav(routeMap(s, 6), o);
  double t = 0.0;
  double scale = 0.80;
  bool ended = false;
  double scale_at_end = 0.0;
  double min_limit = 1e9;
  for (int i = 0; i < 400 && !ended; ++i, t += kDt) {
    const NavStep& st = nav.feed(scaled(s, scale), at(t));
    if (st.diag.state == NavState::navigating) {
      EXPECT_GE(st.diag.speed_limit, o.navigation.end_speed - 1e-12);
      EXPECT_LE(st.diag.speed_limit, o.control.v_straight + 1e-12);
      min_limit = std::min(min_limit, st.diag.speed_limit);
      // Within one frame's ramp of the limit (it drops at each key image switch).
      EXPECT_LE(st.command.v, st.diag.speed_limit + o.control.accel * kDt + 1e-12);
      if (st.diag.end_scale > 0.0) {
        EXPECT_NEAR(st.diag.end_scale, 1.0 / scale, 0.03);
      }
    }
    if (st.diag.state == NavState::end_of_map) {
      ended = true;
      scale_at_end = scale;
      EXPECT_EQ(st.diag.end_reason, EndReason::arrived);
    }
    scale += 0.002;  // driving closer
  }
  ASSERT_TRUE(ended);
  // Two frames in a row at or past the last key image's view, not before.
  EXPECT_GE(scale_at_end, 1.0);
  EXPECT_LE(scale_at_end, 1.0 + 3 * 0.002 + 1e-9);
  // 0.8 m of the 1 m slow zone left from I_N at the start: the limit fell below v_straight.
  EXPECT_LT(min_limit, o.control.v_straight - 0.01);
  // Then a ramp to a standstill that lasts.
  double v = 1.0;
  for (int i = 0; i < 40; ++i, t += kDt) {
    const NavStep& st = nav.feed(scaled(s, scale), at(t));
    EXPECT_EQ(st.diag.state, NavState::end_of_map);
    EXPECT_EQ(st.command.omega, 0.0);
    EXPECT_LE(st.command.v, v + 1e-12);
    v = st.command.v;
  }
  EXPECT_EQ(v, 0.0);
}

TEST(NavigatorEnd, ALossAfterTheViewReachedTheLastKeyImagesIsTheEnd) {
  const Scene s;
  Navigator nav(routeMap(s, 6), endOptions());
  double t = 0.0;
  for (int i = 0; i < 10; ++i, t += kDt) (void)nav.feed(scaled(s, 0.9), at(t));
  ASSERT_EQ(nav.state(), NavState::navigating);
  // One frame at the end's view (the arrival needs two), then the view is gone.
  (void)nav.feed(scaled(s, 1.0), at(t));
  t += kDt;
  ASSERT_EQ(nav.state(), NavState::navigating);
  const features::Features poor = s.view(0, 5);
  for (int i = 0; i < 20 && nav.state() == NavState::navigating; ++i, t += kDt) (void)nav.feed(poor, at(t));
  EXPECT_EQ(nav.state(), NavState::end_of_map);
  EXPECT_EQ(nav.last().diag.end_reason, EndReason::passed);
}

TEST(NavigatorEnd, ALossShortOfTheLastKeyImagesViewIsALoss) {
  const Scene s;
  Navigator nav(routeMap(s, 6), endOptions());
  double t = 0.0;
  for (int i = 0; i < 10; ++i, t += kDt) (void)nav.feed(scaled(s, 0.9), at(t));
  ASSERT_EQ(nav.state(), NavState::navigating);
  const features::Features poor = s.view(0, 5);
  for (int i = 0; i < 20 && nav.state() == NavState::navigating; ++i, t += kDt) (void)nav.feed(poor, at(t));
  EXPECT_EQ(nav.state(), NavState::lost);
  EXPECT_EQ(nav.last().command.v, 0.0);
}

TEST(NavigatorEnd, TheDistanceDrivenIsBoundedByTheTaughtOneWhenTheViewCannotTell) {
  const Scene s;
  const NavigatorOptions o = endOptions();
  Navigator nav(routeMap(s, 6), o);
  // The vertical lines alone: the law steers, but viewScale has nothing to measure.
  const features::Features vertical = scaled(s, 0.9, 0, 12, false);
  double t = 0.0;
  double driven = 0.0;
  int placed_I_P = -1;
  for (int i = 0; i < 2000 && nav.state() != NavState::end_of_map; ++i, t += kDt) {
    const NavStep& st = nav.feed(vertical, at(t));
    if (placed_I_P < 0 && st.diag.state == NavState::navigating) placed_I_P = st.diag.I_P;
    driven += st.command.v * kDt;
  }
  ASSERT_EQ(nav.state(), NavState::end_of_map);
  EXPECT_EQ(nav.last().diag.end_reason, EndReason::distance);
  ASSERT_GE(placed_I_P, 0);
  const double bound = nav.route().remaining(placed_I_P);
  EXPECT_GE(driven, bound - 0.02);
  EXPECT_LE(driven, bound + 0.05);
}

// Held by a stage behind the navigator (the obstacle governor stopping for a person) within
// the slow zone, the robot is sent nothing while the navigator asks for its speed: the bound
// counts what was sent (Navigator::noteSentSpeed), so the hold does not end the route short.
TEST(NavigatorEnd, TheDistanceBoundCountsWhatTheRobotWasSentNotWhatTheNavigatorAsked) {
  const Scene s;
  const NavigatorOptions o = endOptions();
  Navigator nav(routeMap(s, 6), o);
  const features::Features vertical = scaled(s, 0.9, 0, 12, false);
  double t = 0.0;
  int placed_I_P = -1;
  // 60 s held: far longer than the whole bound takes at the navigator's speed.
  for (int i = 0; i < 1200; ++i, t += kDt) {
    nav.noteSentSpeed(0.0);
    const NavStep& st = nav.feed(vertical, at(t));
    if (placed_I_P < 0 && st.diag.state == NavState::navigating) placed_I_P = st.diag.I_P;
    ASSERT_NE(st.diag.state, NavState::end_of_map) << "ended while held, after " << t << " s";
  }
  ASSERT_GE(placed_I_P, 0);
  ASSERT_GT(nav.last().command.v, 0.0) << "the navigator asks to drive on all the while";
  // Released: the robot is sent the navigator's command again.
  double driven = 0.0;
  for (int i = 0; i < 2000 && nav.state() != NavState::end_of_map; ++i, t += kDt) {
    const double sent = nav.last().command.v;
    nav.noteSentSpeed(sent);
    const NavStep& st = nav.feed(vertical, at(t));
    driven += std::min(sent, st.command.v) * kDt;
  }
  ASSERT_EQ(nav.state(), NavState::end_of_map);
  EXPECT_EQ(nav.last().diag.end_reason, EndReason::distance);
  const double bound = nav.route().remaining(placed_I_P);
  EXPECT_GE(driven, bound - 0.02);
  EXPECT_LE(driven, bound + 0.05);
}

TEST(NavigatorEnd, WithoutTheApproachItStopsOnceINIsTheLastKeyImageAsThePaper) {
  const Scene s;
  NavigatorOptions o;
  o.navigation.end_approach = false;
  Navigator nav(routeMap(s, 2), o);
  double t = 0.0;
  for (int i = 0; i < 5 && nav.state() != NavState::end_of_map; ++i, t += kDt) (void)nav.feed(scaled(s, 0.9), at(t));
  EXPECT_EQ(nav.state(), NavState::end_of_map);
  EXPECT_EQ(nav.last().diag.end_reason, EndReason::last_key);
}

TEST(NavigatorEnd, AMapWithoutDistancesOrTimesEndsOnlyFromItsLastSegment) {
  const Scene s;
  map::Map m = routeMap(s, 4, false);
  for (int j = 0; j < 4; ++j) m.key(j).time_s = 0.0;
  Navigator nav(std::move(m), endOptions());
  double t = 0.0;
  // Placed between key images 0 and 1 (ties go to the earlier key image), two away from the
  // last: no speed limit, no end, although the view is the last key image's.
  for (int i = 0; i < 20; ++i, t += kDt) {
    const NavStep& st = nav.feed(scaled(s, 1.0), at(t));
    if (st.diag.state != NavState::navigating) continue;
    EXPECT_LT(st.diag.I_N, 3);
    EXPECT_EQ(st.diag.end_remaining, -1.0);
    EXPECT_TRUE(std::isinf(st.diag.speed_limit));
  }
  EXPECT_EQ(nav.state(), NavState::navigating);
}

// The explicit state machine: restart() from any phase stops the robot and starts over with
// nothing kept from before but the counts of the diagnostic record it clears too.
TEST(NavigatorPhases, RestartFromEveryPhaseStopsAndStartsOver) {
  const Scene s;
  Navigator nav(routeMap(s, 6), endOptions());
  double t = 0.0;
  const auto drive = [&](const features::Features& f, int frames) {
    for (int i = 0; i < frames; ++i, t += kDt) (void)nav.feed(f, at(t));
  };
  EXPECT_EQ(nav.phase(), NavPhase::initializing);
  drive(scaled(s, 0.9), 10);
  EXPECT_EQ(nav.phase(), NavPhase::following);
  nav.restart();
  EXPECT_EQ(nav.phase(), NavPhase::initializing);
  const NavStep& first = nav.feed(scaled(s, 0.9), at(t));
  t += kDt;
  EXPECT_EQ(first.command.v, 0.0) << "initial localization must agree again before moving";
  drive(scaled(s, 0.9), 5);
  drive(scaled(s, 0.9, 12, 24, false), 3);  // the horizontal lines alone: a degenerate J_a
  EXPECT_EQ(nav.phase(), NavPhase::holding);
  nav.restart();
  EXPECT_EQ(nav.phase(), NavPhase::initializing);
  EXPECT_EQ(nav.feed(scaled(s, 0.9), at(t)).command.v, 0.0);
  t += kDt;
  drive(scaled(s, 0.9), 5);
  drive(scaled(s, 1.0), 5);
  EXPECT_EQ(nav.phase(), NavPhase::end_of_map);
  nav.restart();
  EXPECT_EQ(nav.state(), NavState::initializing);
  EXPECT_EQ(nav.last().diag.end_reason, EndReason::arrived) << "the record of the frame before the restart";
  drive(scaled(s, 0.9), 10);
  EXPECT_EQ(nav.phase(), NavPhase::following) << "a restarted Navigator drives on again";
  EXPECT_EQ(nav.last().diag.end_reason, EndReason::none);
}

}  // namespace
}  // namespace linenav
