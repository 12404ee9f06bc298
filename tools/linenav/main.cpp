// SPDX-License-Identifier: MIT
// `linenav`: the offline and bring-up tool (map, demo, profile, sim, robot, camera ...).
// Subcommands live in cmd_*.cpp; see tools/CMakeLists.txt. The conventions every tool
// shares (--version, exit codes, "did you mean", man page) are in tools/common/cli.hpp.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "command.hpp"
#include "linenav/core/log.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/tools/common/cli.hpp"
#include "linenav/tools/common/tool_docs.hpp"

namespace linenav::tools {
void registerCommands(CLI::App& app);
}

int main(int argc, char** argv) {
  CLI::App app{"linenav: teach-and-repeat navigation from line segments"};
  app.require_subcommand(1);
  std::string level = "info";
  app.add_option("--log-level", level, "trace, debug, info, warn, error")->capture_default_str();
  app.parse_complete_callback([&level] {
    linenav::core::LogOptions options;
    options.level = level;
    options.sink = "console";
    linenav::core::setupLogging(options);
  });
  linenav::tools::registerCommands(app);
  linenav::tools::finishCommandLine(app, linenav::tools::linenavDoc());
  try {
    return linenav::tools::parseCommandLine(app, argc, argv).value_or(linenav::tools::kExitOk);
  } catch (const linenav::core::ConfigError& e) {
    std::cerr << "linenav: " << e.what() << "\n";
    return linenav::tools::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "linenav: " << e.what() << "\n";
    return linenav::tools::kExitFailure;
  }
}
