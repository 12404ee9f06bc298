// Navigator through a view that cannot steer (degenerate J_a): on crafted features (three key
// images of the same 24 segments, 12 vertical and 12 horizontal, each with its own random
// descriptor), a frame of the vertical and horizontal lines gives a usable law; a frame of
// the horizontal lines alone gives J_a = mean(rho^2) < j_a_min with no near-vertical line,
// i.e. degenerate. The robot must drive on with the last usable omega for
// degenerate_hold_s, then slow down and stop as lost.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "linenav/core/clock.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"
#include "linenav/pipeline/map/navigator.hpp"

namespace linenav {
namespace {

core::Intrinsics intrinsics() {
  core::Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = 500.0;
  K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

struct Scene {
  core::Intrinsics K = intrinsics();
  std::vector<features::Segment> segments;  // 0..11 vertical, 12..23 horizontal
  cv::Mat descriptors;

  Scene() {
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int i = 0; i < 12; ++i) {
      const float x = 40.0F + 50.0F * static_cast<float>(i);
      const float y0 = 60.0F + 7.0F * static_cast<float>(i % 4);
      segments.push_back(features::makeSegment({x, y0}, {x, y0 + 150.0F + 10.0F * static_cast<float>(i % 3)}, K));
    }
    for (int i = 0; i < 12; ++i) {
      // Rows near the principal point: |rho| <= 0.25, so J_a = mean(rho^2) < 0.1.
      const float y = 180.0F + 10.0F * static_cast<float>(i);
      const float x0 = 30.0F + 35.0F * static_cast<float>(i % 5);
      segments.push_back(features::makeSegment({x0, y}, {x0 + 180.0F + 15.0F * static_cast<float>(i % 4), y}, K));
    }
    descriptors.create(static_cast<int>(segments.size()), 36, CV_8U);
    for (int r = 0; r < descriptors.rows; ++r) {
      for (int c = 0; c < descriptors.cols; ++c)
        descriptors.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(byte(rng));
    }
  }

  // The segments listed, the vertical ones shifted right by shift_px.
  features::Features view(int first, int last, float shift_px = 0.0F) const {
    features::Features f;
    f.kind = features::DescriptorKind::FastLbd;
    f.width = K.width;
    f.height = K.height;
    f.descriptors.create(last - first, descriptors.cols, CV_8U);
    for (int i = first; i < last; ++i) {
      const features::Segment& s = segments[static_cast<std::size_t>(i)];
      const bool vertical = i < 12;
      const cv::Point2f d(vertical ? shift_px : 0.0F, 0.0F);
      f.segments.push_back(features::makeSegment(s.a + d, s.b + d, K));
      descriptors.row(i).copyTo(f.descriptors.row(i - first));
    }
    return f;
  }

  map::Map makeMap() const {
    map::Map m(K, map::MapParams{});
    for (int k = 0; k < 3; ++k) {
      map::KeyImage key;
      key.frame = k;
      key.features = view(0, 24);
      m.appendKeyImage(std::move(key));
    }
    return m;
  }
};

core::Timestamp at(double t) {
  return core::Timestamp(core::fromSeconds(t));
}

TEST(NavigatorDegenerate, DrivesThroughOnTheLastUsableOmegaForTheHoldThenStops) {
  const Scene s;
  NavigatorOptions o;
  o.degenerate_hold_s = 1.0;
  Navigator nav(s.makeMap(), o);
  const double dt = 0.05;
  double t = 0.0;
  // Usable frames: the vertical lines 6 px right of the key images' -> a right turn.
  const features::Features usable = s.view(0, 24, 6.0F);
  double omega_usable = 0.0;
  for (int i = 0; i < 40; ++i, t += dt) {
    const NavStep& st = nav.feed(usable, at(t));
    if (i > 2) {
      ASSERT_EQ(st.diag.state, NavState::navigating) << "frame " << i;
      ASSERT_TRUE(st.diag.ibvs == control::IbvsStatus::ok || st.diag.ibvs == control::IbvsStatus::guarded);
    }
    omega_usable = st.diag.omega_law;
  }
  ASSERT_LT(omega_usable, 0.0);
  const double v_before = nav.last().command.v;
  ASSERT_GT(v_before, 0.1);

  // The horizontal lines alone: degenerate, held for 1 s on the last omega at speed.
  const features::Features flat = s.view(12, 24);
  int held = 0;
  for (; t < 40 * dt + 0.95; t += dt) {
    const NavStep& st = nav.feed(flat, at(t));
    ASSERT_EQ(st.diag.ibvs, control::IbvsStatus::degenerate);
    ASSERT_EQ(st.diag.state, NavState::navigating);
    EXPECT_NEAR(st.command.omega, omega_usable, 1e-9);
    EXPECT_NEAR(st.command.v, v_before, 1e-9);
    ++held;
  }
  EXPECT_GE(held, 18);
  // After the hold: slows down, then lost_after_frames frames later stopped as lost.
  bool lost = false;
  for (int i = 0; i < 20 && !lost; ++i, t += dt) {
    const NavStep& st = nav.feed(flat, at(t));
    lost = st.diag.state == NavState::lost;
    if (lost) {
      EXPECT_EQ(st.command.v, 0.0);
      EXPECT_EQ(st.command.omega, 0.0);
    } else {
      EXPECT_LT(st.command.v, v_before);
    }
  }
  EXPECT_TRUE(lost);
}

TEST(NavigatorDegenerate, ZeroHoldSlowsDownAtOnce) {
  const Scene s;
  NavigatorOptions o;
  o.degenerate_hold_s = 0.0;
  Navigator nav(s.makeMap(), o);
  const double dt = 0.05;
  double t = 0.0;
  const features::Features usable = s.view(0, 24, 6.0F);
  for (int i = 0; i < 40; ++i, t += dt) (void)nav.feed(usable, at(t));
  const double v_before = nav.last().command.v;
  ASSERT_GT(v_before, 0.1);
  const NavStep& st = nav.feed(s.view(12, 24), at(t));
  EXPECT_EQ(st.diag.ibvs, control::IbvsStatus::degenerate);
  EXPECT_LT(st.command.v, v_before);
}

TEST(NavigatorDegenerate, HoldOutsideItsRangeIsRefused) {
  const Scene s;
  NavigatorOptions o;
  o.degenerate_hold_s = -1.0;
  EXPECT_THROW(Navigator(s.makeMap(), o), std::invalid_argument);
}

}  // namespace
}  // namespace linenav
