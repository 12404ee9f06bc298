// SPDX-License-Identifier: MIT
// `linenav record recover DIR`: completes a teach recording that linenavd did not finish
// (a crash, a power cut): keeps every index row whose frame is on disk, drops a row the
// crash cut short and stray frames, and writes recording.yaml from the partial header
// linenavd wrote when the recording started. See pipeline/runtime/teach_session.hpp.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "command.hpp"
#include "linenav/pipeline/runtime/teach_session.hpp"

namespace linenav::tools {

void register_recover(CLI::App& app) {
  CLI::App& record = commandGroup(app, "record", "Recordings: import, recover");
  auto dir = std::make_shared<std::string>();
  CLI::App* cmd = record.add_subcommand("recover", "Complete a recording whose recorder crashed (frames kept up to the last one written)");
  cmd->add_option("DIR", *dir, "recording directory")->required();
  auto json = std::make_shared<bool>(false);
  addJsonFlag(cmd, *json);
  cmd->callback([dir, json] {
    try {
      const pipeline::RecoveryResult r = pipeline::recoverRecording(*dir);
      if (*json) {
        printJson(
            {{"recording", *dir}, {"frames", r.frames}, {"torn_rows", r.torn_rows}, {"stray_frames", r.stray_frames}});
        return;
      }
      std::printf("%s: recovered %lld frames (%lld torn index rows dropped, %lld stray frame files removed)\n",
                  dir->c_str(), static_cast<long long>(r.frames), static_cast<long long>(r.torn_rows),
                  static_cast<long long>(r.stray_frames));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "linenav record recover: %s\n", e.what());
      exitWith(1);
    }
  });
}

}  // namespace linenav::tools
