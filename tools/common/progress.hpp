// SPDX-License-Identifier: MIT
// Progress of a long command (record import, map build, profile, demo, sim record), the one
// helper all of them use. It writes to stderr, so stdout stays the command's report (and its
// --json). On a terminal: a bar redrawn in place, at most ten times a second. Otherwise (a
// log file, a pipe, CI, systemd's journal): plain lines, one per tenth of the work when its
// total is known, one every 10 s when it is not, and a last one at the end; never a '\r'.
// LINENAV_PROGRESS=bar|lines|off in the environment overrides the choice.
#pragma once

#include <chrono>
#include <string>

namespace linenav::tools {

class Progress {
 public:
  enum class Mode { bar, lines, off };

  // `label` starts every line ("map build"); `total` is the amount of work in `unit`
  // ("frames", "s"), <= 0 when unknown. enabled = false shows nothing (e.g. under --json
  // for commands whose figures are only the JSON).
  Progress(std::string label, double total, std::string unit, bool enabled = true);
  ~Progress();  // finish(): a terminal's cursor never stays on the bar's line
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // `done` of the total so far; `detail` follows the figures ("12 key images").
  void update(double done, const std::string& detail = {});
  // A message on a line of its own; on a terminal the bar is redrawn below it.
  void note(const std::string& message);
  // The final figures (the last update's detail when empty); later calls do nothing.
  void finish(const std::string& detail = {});
  // A new total (a phase whose length became known).
  void restart(std::string label, double total, std::string unit);

  [[nodiscard]] Mode mode() const noexcept { return mode_; }
  // What the environment gives: LINENAV_PROGRESS, else bar on a terminal (not TERM=dumb),
  // else lines.
  [[nodiscard]] static Mode defaultMode();

 private:
  void drawBar(bool force);
  void printLine();
  [[nodiscard]] std::string figures() const;

  using Clock = std::chrono::steady_clock;
  std::string label_;
  double total_;
  std::string unit_;
  Mode mode_;
  double done_ = 0.0;
  std::string detail_;
  bool finished_ = false;
  bool started_ = false;
  bool bar_shown_ = false;
  int last_tenth_ = 0;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_draw_{};
  Clock::time_point last_line_ = Clock::now();
  std::size_t last_width_ = 0;
};

}  // namespace linenav::tools
