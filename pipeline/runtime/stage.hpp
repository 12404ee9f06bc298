// SPDX-License-Identifier: MIT
// The stages of the repeat pipeline, by name (status, the watchdog's verdicts). Header only,
// so clients (linenavctl) can print per-stage figures without the pipeline library.
#pragma once

#include <cstddef>
#include <cstdint>

#include "linenav/core/enum_names.hpp"

namespace linenav::pipeline {

enum class Stage : std::uint8_t { acquire, extract, match, control, count };
inline constexpr std::size_t kStageCount = static_cast<std::size_t>(Stage::count);

inline constexpr core::EnumNames<Stage, kStageCount> kStageNames{{"acquire", "extract", "match", "control"}};

[[nodiscard]] constexpr const char* toString(Stage s) noexcept {
  return kStageNames.name(s);
}

}  // namespace linenav::pipeline
