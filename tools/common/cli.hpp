// SPDX-License-Identifier: MIT
// The command-line conventions the three linenav tools (linenav, linenavd, linenavctl)
// share, so that a user meets them the same everywhere:
// - `--version`: the project version and the git commit (version.hpp);
// - exit codes (ExitCode), listed at the end of every `--help` and in the man pages;
// - a mistyped command or option is named, with the closest one suggested, at every level
//   (`linenav mapp build`: "unknown command 'mapp'; did you mean 'map'?");
// - the man page and the bash completion are generated from the very command tree the
//   parser uses (hidden options the build runs, see tools/common/CMakeLists.txt), so neither
//   can drift from the code.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

namespace linenav::tools {

// Exit codes of every linenav tool; scripts may rely on these numbers. The message on
// stderr says what went wrong.
enum ExitCode : int {
  kExitOk = 0,       // done
  kExitFailure = 1,  // the command ran and did not succeed: a run that did not complete, a
                     // file that could not be read or written, a request the daemon refused
  kExitUsage = 2,    // unknown command or option, bad value, invalid configuration: nothing done
  kExitDevice = 3,   // a camera or robot could not be opened, or stopped answering
};

// What the generated man page says beyond the command tree.
struct ToolDoc {
  std::string name;         // "linenav"
  int man_section = 1;      // 8 for the daemon
  std::string summary;      // the NAME line: "linenav - <summary>"
  std::string description;  // DESCRIPTION; a blank line starts a new paragraph
  std::string exit_status;  // "CODE\tMEANING" lines; standardExitStatus() for most tools
  std::string files;        // "PATH\tWHAT" lines for FILES; may be empty
  std::string see_also;     // "linenavd(8), linenavctl(1)"
};

// The exit codes above as "CODE\tMEANING" lines, without kExitDevice when the tool opens no
// device.
[[nodiscard]] std::string standardExitStatus(bool opens_devices);

// Call once every option and subcommand is registered: adds --version, the tool's exit
// codes as the epilogue of its own and every subcommand's --help, and the hidden
// generators the build runs (--generate-man FILE, --generate-bash-completion FILE).
void finishCommandLine(CLI::App& app, const ToolDoc& doc);

// Parses argv and runs the subcommands' callbacks. Returns the code to exit with when the
// program should end now (help, version, a generator, a command-line error whose message it
// printed, or a command's exitWith code), or nothing when the program should go on.
// Exceptions other than CLI11's pass through to the caller.
[[nodiscard]] std::optional<int> parseCommandLine(CLI::App& app, int argc, const char* const* argv);

// The candidates closest to `word` (edit distance with transpositions, at most 1 for words
// of up to 4 letters and 2 beyond, or `word` a prefix of exactly one), best first; empty
// when none is close enough to suggest.
[[nodiscard]] std::vector<std::string> closestNames(const std::string& word,
                                                    const std::vector<std::string>& candidates);

// The man page (roff) and the bash completion script of a command tree.
[[nodiscard]] std::string manPage(const CLI::App& app, const ToolDoc& doc);
[[nodiscard]] std::string bashCompletion(const CLI::App& app, const std::string& tool);

}  // namespace linenav::tools
