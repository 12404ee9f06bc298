// Shared helpers for the `linenav` subcommand files (cmd_*.cpp).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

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

// Ends the command with an exit code (CLI11 passes it through without printing).
[[noreturn]] inline void exitWith(int code) { throw CLI::RuntimeError(code); }

}  // namespace linenav::tools
