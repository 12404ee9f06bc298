// SPDX-License-Identifier: MIT
// Logging setup for every linenav binary. Three shapes:
// - console: coloured, with time, for people at a terminal;
// - journal: plain "<level> message" lines with sd-daemon priority prefixes and no colour
//   or timestamps, because journald adds its own (chosen automatically under systemd);
// - an optional size-rotated file next to either.
// With async, records go through spdlog's thread pool so a stage that logs near the data
// path never waits on a terminal or disk.
#pragma once

#include <spdlog/spdlog.h>

#include <string>

namespace linenav::core {

struct LogOptions {
  std::string level = "info";
  std::string sink = "auto";  // auto | console | journal
  std::string file;           // empty: no file
  int file_max_mb = 10;
  int file_count = 3;
  bool async = false;
  std::string name = "linenav";
};

// True when stderr is connected to journald (systemd sets JOURNAL_STREAM).
[[nodiscard]] bool runningUnderJournal();

// Installs the default logger; safe to call again (replaces it).
void setupLogging(const LogOptions& options);

}  // namespace linenav::core
