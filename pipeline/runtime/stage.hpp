// The stages of the repeat pipeline, by name (status, the watchdog's verdicts). Header only,
// so clients (linenavctl) can print per-stage figures without the pipeline library.
#pragma once

#include <cstddef>
#include <cstdint>

namespace linenav::pipeline {

enum class Stage : std::uint8_t { acquire, extract, match, control, count };
inline constexpr std::size_t kStageCount = static_cast<std::size_t>(Stage::count);

[[nodiscard]] constexpr const char* toString(Stage s) noexcept {
  switch (s) {
    case Stage::acquire:
      return "acquire";
    case Stage::extract:
      return "extract";
    case Stage::match:
      return "match";
    case Stage::control:
      return "control";
    case Stage::count:
      break;
  }
  return "?";
}

}  // namespace linenav::pipeline
