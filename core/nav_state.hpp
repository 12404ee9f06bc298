// SPDX-License-Identifier: MIT
// The navigator's public state: what the repeat pipeline acts on and the status reports.
// Shared by the navigator (pipeline/map), the daemon and the control client, with its names
// in one table; header-only, so the client library needs nothing linked for it.
#pragma once

#include <cstdint>

#include "linenav/core/enum_names.hpp"

namespace linenav::core {

enum class NavState : std::uint8_t {
  initializing,  // initial localization has not succeeded yet; stopped
  navigating,    // following the map
  lost,          // localization lost; stopped, re-running initial localization
  end_of_map,    // reached the end; stopping / stopped
};

inline constexpr EnumNames<NavState, 4> kNavStateNames{{"initializing", "navigating", "lost", "end_of_map"}};
static_assert(kNavStateNames.size() == static_cast<std::size_t>(NavState::end_of_map) + 1);

[[nodiscard]] constexpr const char* toString(NavState s) noexcept {
  return kNavStateNames.name(s);
}

}  // namespace linenav::core
