// SPDX-License-Identifier: MIT
// The scripted teach driver's steering, the one copy: pure pursuit towards the point
// `lookahead` further along the path's centre line, at the world file's `speed` on straight
// parts and `turn_speed` within `turn_zone` of a corner (the paper's speeds). Far off the
// path's heading (|alpha| > 1.2 rad) it turns on the spot first. Past the end of the path
// the target runs on along the last segment, so the heading stays put.
//
// runTeach (teach.hpp) steers its unicycle with it; drivers/devices drives the simulated
// Pioneer with it in teach mode (teach.driver = path).
#pragma once

#include <optional>

#include "linenav/core/types.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

// The path counts as driven once the robot projects within this of its end.
inline constexpr double kPathEndTolerance = 0.03;  // m

// The command at `pose`, whose projection onto `path` is `projection`.
[[nodiscard]] core::VelocityCommand pursue(const Path& path, const PathDesc& speeds, const core::Pose2& pose,
                                           const Path::Projection& projection, double lookahead);

// The world file's speed at `projection`: turn_speed within turn_zone of a corner, else speed.
[[nodiscard]] double pathSpeed(const Path& path, const PathDesc& speeds, const Path::Projection& projection);

// The steering of pursue() at forward speed `v` (a person-like teacher sets its own).
[[nodiscard]] core::VelocityCommand pursueAt(const Path& path, const core::Pose2& pose,
                                             const Path::Projection& projection, double lookahead, double v);

// The same from the pose alone; nothing once the path is driven to its end.
[[nodiscard]] std::optional<core::VelocityCommand> pursue(const Path& path, const PathDesc& speeds,
                                                          const core::Pose2& pose, double lookahead);

}  // namespace linenav::sim
