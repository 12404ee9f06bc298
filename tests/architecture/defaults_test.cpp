// SPDX-License-Identifier: MIT
// Parameters owned once: every library's parameter struct, default-constructed, holds what
// the daemon runs with the shipped conf/linenavd.yaml and with an empty config, so a test or
// a tool that builds an object with its defaults exercises what the robot does.
#include <gtest/gtest.h>

#include <tuple>

#include "linenav/control/ibvs_law.hpp"
#include "linenav/control/obstacle_governor.hpp"
#include "linenav/control/speed_profile.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/map/switching.hpp"
#include "linenav/pipeline/matching/match.hpp"
#include "linenav/tests/support/configs.hpp"

namespace linenav {
namespace {

TEST(Defaults, EveryLibrarysParametersAreTheShippedConfigs) {
  for (const core::DaemonConfig& c : test::shippedAndEmptyConfigs()) {
    const auto law = [](const control::IbvsParams& p) {
      return std::tuple(p.lambda, p.h1, p.h2, p.epsilon, p.lateral_gain, p.outlier_k);
    };
    EXPECT_EQ(law(control::IbvsParams{}), law(control::IbvsParams::fromConfig(c.control)));
    const auto speed = [](const control::SpeedProfileParams& p) {
      return std::tuple(p.v_straight, p.v_turn, p.turn_omega, p.accel, p.max_v, p.max_omega);
    };
    EXPECT_EQ(speed(control::SpeedProfileParams{}), speed(control::SpeedProfileParams::fromConfig(c.control)));
    EXPECT_EQ(features::ExtractorOptions{}.describe_smoothing,
              features::ExtractorOptions::fromConfig(c.features).describe_smoothing);
    EXPECT_EQ(matching::Match2Options{}.three_view_nearest,
              matching::Match2Options::fromConfig(c.matching).three_view_nearest);
    const map::MapBuilderOptions builder = map::MapBuilderOptions::fromConfig(c);
    EXPECT_EQ(map::SelectorParams{}.min_three_view_matches, builder.selector.min_three_view_matches);
    EXPECT_EQ(map::SelectorParams{}.min_inlier_ratio, builder.selector.min_inlier_ratio);
    const map::SwitchingParams switching = map::SwitchingParams::fromConfig(c.navigation);
    EXPECT_EQ(map::SwitchingParams{}.min_matches, switching.min_matches);
    EXPECT_EQ(map::SwitchingParams{}.lost_after_frames, switching.lost_after_frames);
    EXPECT_EQ(map::LocalizerParams{}.min_matches, c.navigation.min_matches);
    const auto bridge = [](const core::NavigationConfig& n) {
      return std::tuple(n.bridge_rad, n.bridge_s, n.bridge_keys, n.lost_after_frames, n.min_matches);
    };
    EXPECT_EQ(bridge(NavigatorOptions{}.navigation), bridge(NavigatorOptions::fromConfig(c).navigation));
    const auto obstacle = [](const control::ObstacleGovernorParams& p) {
      return std::tuple(p.enabled, p.slow_distance, p.stop_distance, p.corridor_margin, p.creep_speed, p.deceleration,
                        p.reaction_time, p.resume_distance, p.resume_delay_s, p.resume_accel, p.rotate_margin,
                        p.silent_timeout_s, p.cone_spread);
    };
    EXPECT_EQ(obstacle(control::ObstacleGovernorParams{}),
              obstacle(control::ObstacleGovernorParams::fromConfig(c.obstacle)));
    EXPECT_FALSE(control::ObstacleGovernorParams::fromConfig(c.obstacle).validate().has_value());
  }
}

}  // namespace
}  // namespace linenav
