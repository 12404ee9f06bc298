// `linenav`: the offline and bring-up tool (map, demo, profile, sim, robot, camera ...).
// Subcommands live in cmd_*.cpp; see tools/CMakeLists.txt.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "linenav/core/log.hpp"
#include "linenav/core/yaml_reader.hpp"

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const linenav::core::ConfigError& e) {
    std::cerr << "linenav: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "linenav: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
