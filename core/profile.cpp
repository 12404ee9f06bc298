// SPDX-License-Identifier: MIT
// Configuration profiles and the table of departures from the paper; see profile.hpp.
#include "linenav/core/profile.hpp"

#include <array>
#include <map>

namespace linenav::core {

namespace {

// Every default that differs from Bista et al. 2016, with the paper's value. The README's
// "Where linenav departs from the paper" says why each default differs; keep the two in step
// (tests/unit/core/profile_test.cpp checks that it lists every key with this value).
constexpr std::array kPaperDepartures{
    // Key image selection (Sec. II-C).
    Departure{"navigation.min_three_view_matches", "20"},
    Departure{"navigation.min_three_view_fraction", "0"},
    Departure{"navigation.min_motion_px", "0"},
    Departure{"navigation.rematch_key_lines", "false"},
    // Line features and matching (Sec. II-B).
    Departure{"features.describe_smoothing_px", "0"},
    Departure{"matching.three_view_nearest", "false"},
    // Localization (Sec. II-D).
    Departure{"navigation.segment_check", "false"},
    Departure{"navigation.initial_agreement", "1"},
    Departure{"navigation.bridge_rad", "0"},
    Departure{"navigation.degenerate_hold_s", "0"},
    Departure{"navigation.degenerate_decay_s", "0"},
    // The end of the route and key image switching (Sec. II-D).
    Departure{"navigation.end_approach", "false"},
    Departure{"navigation.end_slow_m", "0"},
    Departure{"navigation.switch_trial_frames", "0"},
    Departure{"navigation.ambiguity_ratio", "0"},
    // The control law (Sec. II-E, eq. 13/14).
    Departure{"control.h1", "0.6"},
    Departure{"control.h2", "0.4"},
    Departure{"control.lateral_gain", "0"},
    Departure{"control.outlier_k", "0"},
    Departure{"control.min_three_view_lines", "3"},
    Departure{"control.two_view_h2", "0"},
    Departure{"control.j_a_min", "0"},
    // Speed (Sec. II-E: "reduced to smaller constant value when turning").
    Departure{"control.turn_exit_fraction", "1"},
    Departure{"control.turn_hold_s", "0"},
};

constexpr std::array<std::string_view, 2> kProfiles{"default", "paper"};

// The table as a YAML document, one mapping per section.
std::string paperYaml() {
  std::map<std::string_view, std::string> sections;
  for (const Departure& d : kPaperDepartures) {
    const std::size_t dot = d.key.find('.');
    std::string& body = sections[d.key.substr(0, dot)];
    body += "  " + std::string(d.key.substr(dot + 1)) + ": " + std::string(d.paper) + "\n";
  }
  std::string yaml;
  for (const auto& [section, body] : sections) yaml += std::string(section) + ":\n" + body;
  return yaml;
}

}  // namespace

std::span<const Departure> paperDepartures() noexcept {
  return kPaperDepartures;
}

std::span<const std::string_view> profileNames() noexcept {
  return kProfiles;
}

DaemonConfig profileBase(std::string_view name) {
  if (name == "default") return DaemonConfig{};
  if (name != "paper") throw ConfigError("unknown profile '" + std::string(name) + "': must be default or paper");
  YamlReader table = YamlReader::fromString(paperYaml(), "profile paper (core/profile.cpp)");
  DaemonConfig c = readConfig(table, DaemonConfig{});
  c.profile = "paper";
  return c;
}

DaemonConfig readProfile(YamlReader& root) {
  std::string name = "default";
  root.get("profile", name, oneOf({std::string(kProfiles[0]), std::string(kProfiles[1])}));
  return profileBase(name);
}

}  // namespace linenav::core
