// SPDX-License-Identifier: MIT
// Shared helpers for the `linenav` subcommand files (cmd_*.cpp). The conventions all three
// tools share (exit codes, progress, --version) are in tools/common/.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

#include "linenav/core/types.hpp"
#include "linenav/tools/common/cli.hpp"
#include "linenav/tools/common/progress.hpp"

namespace linenav::tools {

// A subcommand group such as "sim" or "map" that several cmd_*.cpp files add children
// to: returns the existing group or creates it.
inline CLI::App& commandGroup(CLI::App& app, const std::string& name, const std::string& description) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    if (sub->get_name() == name) return *sub;
  }
  CLI::App* group = app.add_subcommand(name, description);
  group->require_subcommand(1);
  return *group;
}

// Ends the command with an exit code (CLI11 passes it through without printing); the
// codes are ExitCode in tools/common/cli.hpp.
[[noreturn]] inline void exitWith(int code) { throw CLI::RuntimeError(code); }

// The --json flag every reporting command takes, with the same help text.
inline CLI::Option* addJsonFlag(CLI::App* cmd, bool& json) {
  return cmd->add_flag("--json", json, "print the report as one JSON object on stdout");
}

// One JSON document on one line of stdout (what --json prints).
inline void printJson(const nlohmann::json& j) {
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
}

// The JSON shapes several reports share.
inline nlohmann::json toJson(const core::Intrinsics& k) {
  return {{"width", k.width}, {"height", k.height},        {"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx},
          {"cy", k.cy},       {"distortion", k.distortion}};
}
inline nlohmann::json toJson(const core::Pose2& p) {
  return {{"x", p.x}, {"y", p.y}, {"theta", p.theta}};
}

}  // namespace linenav::tools
