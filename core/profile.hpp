// SPDX-License-Identifier: MIT
// Configuration profiles: `profile: paper` at the top of the config sets every departure of
// linenav's defaults from Bista et al. 2016 back to the paper's value.
//
// A profile is the starting point of the config, not an override: the profile's values replace
// the built-in defaults, then the sections of the file are read over them, so a key written in a
// section always wins (`profile: paper` with `control: {lateral_gain: 4.0}` is the paper's
// method plus the lateral term). Absent or `profile: default` starts from the built-in defaults.
//
// The departures are one table (profile.cpp, kPaperDepartures): each entry is a config key and
// the paper's value for it as YAML. Adding a departure is one line there (and its paragraph in
// the README's "Where linenav departs from the paper"); the values pass through the same reader
// and checks as a config file, and a unit test checks that every key exists and that the README
// lists it with its value.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "linenav/core/config.hpp"
#include "linenav/core/yaml_reader.hpp"

namespace linenav::core {

// One departure from the paper: `key` is "section.name" in conf/linenavd.yaml, `paper` the
// paper's value as a YAML scalar.
struct Departure {
  std::string_view key;
  std::string_view paper;
};

[[nodiscard]] std::span<const Departure> paperDepartures() noexcept;

// The profile names the config accepts: "default" and "paper".
[[nodiscard]] std::span<const std::string_view> profileNames() noexcept;

// The configuration a profile starts from: the built-in defaults with the profile's values.
// Throws ConfigError for an unknown name.
[[nodiscard]] DaemonConfig profileBase(std::string_view name);

// Reads the top-level `profile` key (absent = "default") and returns the profile's base,
// with DaemonConfig::profile set; the caller reads the sections over it.
[[nodiscard]] DaemonConfig readProfile(YamlReader& root);

}  // namespace linenav::core
