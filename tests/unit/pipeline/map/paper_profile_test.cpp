// SPDX-License-Identifier: MIT
// The paper profile reaches the option structs the pipeline runs with: every fromConfig()
// carries the departures' keys (core/profile.hpp), and the built-in config defaults are the
// option structs' own defaults, so `profile: default` changes nothing.
#include <gtest/gtest.h>

#include "linenav/control/ibvs_law.hpp"
#include "linenav/control/speed_profile.hpp"
#include "linenav/core/profile.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/map/switching.hpp"

namespace linenav {
namespace {

TEST(PaperProfile, OptionStructsCarryThePapersValues) {
  const core::DaemonConfig paper = core::profileBase("paper");
  const map::MapBuilderOptions b = map::MapBuilderOptions::fromConfig(paper);
  EXPECT_EQ(b.selector.min_three_view_matches, 20);
  EXPECT_DOUBLE_EQ(b.selector.min_three_view_fraction, 0.0);
  EXPECT_DOUBLE_EQ(b.selector.min_motion_px, 0.0);
  EXPECT_FALSE(b.selector.rematch_key_lines);
  EXPECT_FALSE(b.selector.match.three_view_nearest);
  EXPECT_DOUBLE_EQ(b.extractor.describe_smoothing, 0.0);

  const NavigatorOptions n = NavigatorOptions::fromConfig(paper);
  EXPECT_EQ(n.initial_agreement, 1);
  EXPECT_DOUBLE_EQ(n.degenerate_hold_s, 0.0);
  EXPECT_DOUBLE_EQ(n.degenerate_decay_s, 0.0);
  EXPECT_FALSE(n.navigation.segment_check);
  EXPECT_DOUBLE_EQ(n.navigation.bridge_rad, 0.0);
  EXPECT_DOUBLE_EQ(n.navigation.ambiguity_ratio, 0.0);
  const map::SwitchingParams sw = map::SwitchingParams::fromConfig(n.navigation);
  EXPECT_TRUE(sw.end_at_last_key);  // the end is I_N = the last key image
  EXPECT_EQ(sw.trial_frames, 0);    // every switch trusted at once
  EXPECT_FALSE(n.match.three_view_nearest);
  EXPECT_DOUBLE_EQ(n.extractor.describe_smoothing, 0.0);

  const control::IbvsParams law = control::IbvsParams::fromConfig(paper.control);
  EXPECT_DOUBLE_EQ(law.j_a_min, 0.0);
  EXPECT_DOUBLE_EQ(law.lateral_gain, 0.0);
  EXPECT_DOUBLE_EQ(law.outlier_k, 0.0);
  EXPECT_DOUBLE_EQ(law.h1, 0.6);
  EXPECT_DOUBLE_EQ(law.h2, 0.4);
  EXPECT_NO_THROW(control::IbvsLaw{law});

  const control::SpeedProfileParams speed = control::SpeedProfileParams::fromConfig(paper.control);
  EXPECT_DOUBLE_EQ(speed.turn_omega_exit, speed.turn_omega);  // one threshold, no hysteresis
  EXPECT_DOUBLE_EQ(speed.turn_hold_s, 0.0);
  EXPECT_NO_THROW(control::SpeedProfile{speed});
}

TEST(PaperProfile, ConfigDefaultsAreTheOptionStructsDefaults) {
  const core::DaemonConfig c;
  const map::MapBuilderOptions b = map::MapBuilderOptions::fromConfig(c);
  const map::SelectorParams s;
  EXPECT_EQ(b.selector.min_three_view_matches, s.min_three_view_matches);
  EXPECT_DOUBLE_EQ(b.selector.min_three_view_fraction, s.min_three_view_fraction);
  EXPECT_DOUBLE_EQ(b.selector.min_motion_px, s.min_motion_px);
  EXPECT_EQ(b.selector.rematch_key_lines, s.rematch_key_lines);
  EXPECT_DOUBLE_EQ(b.selector.ransac.threshold_px, s.ransac.threshold_px);

  const NavigatorOptions n = NavigatorOptions::fromConfig(c);
  const NavigatorOptions d;
  EXPECT_EQ(n.initial_agreement, d.initial_agreement);
  EXPECT_DOUBLE_EQ(n.degenerate_hold_s, d.degenerate_hold_s);
  EXPECT_DOUBLE_EQ(n.degenerate_decay_s, d.degenerate_decay_s);
  EXPECT_EQ(n.navigation.segment_check, map::LocalizerParams{}.segment_check);

  EXPECT_DOUBLE_EQ(control::IbvsParams::fromConfig(c.control).j_a_min, control::IbvsParams{}.j_a_min);
  const control::SpeedProfileParams sp = control::SpeedProfileParams::fromConfig(c.control);
  EXPECT_DOUBLE_EQ(sp.turn_hold_s, control::SpeedProfileParams{}.turn_hold_s);
  EXPECT_DOUBLE_EQ(sp.turn_omega_exit, control::SpeedProfileParams{}.turn_omega_exit);
}

}  // namespace
}  // namespace linenav
