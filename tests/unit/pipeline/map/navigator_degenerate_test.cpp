// SPDX-License-Identifier: MIT
// Navigator through a view that cannot steer (degenerate J_a): on crafted features (three key
// images of the same 24 segments, 12 vertical and 12 horizontal, each with its own random
// descriptor), a frame of the vertical and horizontal lines gives a usable law; a frame of
// the horizontal lines alone gives J_a = mean(rho^2) < j_a_min with no near-vertical line,
// i.e. degenerate. The robot must drive on with the last usable omega for
// degenerate_hold_s (decaying with degenerate_decay_s), then slow down and stop as lost.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "crafted_scene.hpp"
#include "linenav/pipeline/map/navigator.hpp"

namespace linenav {
namespace {

using test::at;
using test::Scene;

TEST(NavigatorDegenerate, DrivesThroughOnTheLastUsableOmegaForTheHoldThenStops) {
  const Scene s;
  NavigatorOptions o;
  o.degenerate_hold_s = 1.0;
  o.degenerate_decay_s = 0.0;  // held as is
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

TEST(NavigatorDegenerate, TheHeldOmegaDecaysWithItsTimeConstant) {
  const Scene s;
  NavigatorOptions o;
  o.degenerate_hold_s = 1.0;
  o.degenerate_decay_s = 0.5;
  Navigator nav(s.makeMap(), o);
  const double dt = 0.05;
  double t = 0.0;
  const features::Features usable = s.view(0, 24, 6.0F);
  double omega_usable = 0.0;
  for (int i = 0; i < 40; ++i, t += dt) omega_usable = nav.feed(usable, at(t)).diag.omega_law;
  ASSERT_LT(omega_usable, -0.01);
  const double v_before = nav.last().command.v;

  // After k degenerate frames, omega = omega_usable exp(-k dt / 0.5), at the same speed.
  const features::Features flat = s.view(12, 24);
  for (int k = 1; k <= 18; ++k, t += dt) {
    const NavStep& st = nav.feed(flat, at(t));
    ASSERT_EQ(st.diag.ibvs, control::IbvsStatus::degenerate);
    EXPECT_NEAR(st.command.omega, omega_usable * std::exp(-k * dt / 0.5), 1e-9) << "frame " << k;
    EXPECT_NEAR(st.command.v, v_before, 1e-9);
  }
  // A usable frame again: the law's omega, nothing of the decay left over.
  const NavStep& st = nav.feed(usable, at(t));
  EXPECT_NEAR(st.command.omega, st.diag.omega_law, 1e-9);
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
  o.degenerate_hold_s = 1.0;
  o.degenerate_decay_s = -0.1;
  EXPECT_THROW(Navigator(s.makeMap(), o), std::invalid_argument);
}

}  // namespace
}  // namespace linenav
