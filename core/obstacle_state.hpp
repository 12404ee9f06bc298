// SPDX-License-Identifier: MIT
// The obstacle governor's public state (control/obstacle_governor.hpp): what it does and why
// it stopped. Shared by the governor, the daemon's status and the control client, with their
// names in one table each; header-only, so the client library needs nothing linked for it.
#pragma once

#include <cstdint>

#include "linenav/core/enum_names.hpp"

namespace linenav::core {

enum class ObstacleState : std::uint8_t { disabled, clear, slowing, blocked };
enum class BlockReason : std::uint8_t { none, obstacle, bumper, sonar_silent };

inline constexpr EnumNames<ObstacleState, 4> kObstacleStateNames{{"disabled", "clear", "slowing", "blocked"}};
static_assert(kObstacleStateNames.size() == static_cast<std::size_t>(ObstacleState::blocked) + 1);
inline constexpr EnumNames<BlockReason, 4> kBlockReasonNames{{"none", "obstacle", "bumper", "sonar_silent"}};
static_assert(kBlockReasonNames.size() == static_cast<std::size_t>(BlockReason::sonar_silent) + 1);

[[nodiscard]] constexpr const char* toString(ObstacleState s) noexcept {
  return kObstacleStateNames.name(s);
}
[[nodiscard]] constexpr const char* toString(BlockReason r) noexcept {
  return kBlockReasonNames.name(r);
}

}  // namespace linenav::core
