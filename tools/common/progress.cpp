// SPDX-License-Identifier: MIT
#include "linenav/tools/common/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace linenav::tools {

namespace {

constexpr auto kBarInterval = std::chrono::milliseconds(100);
constexpr auto kLineInterval = std::chrono::seconds(10);  // when the total is unknown
constexpr int kBarWidth = 30;

std::string format(const char* fmt, double a, double b = 0.0) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

// Whole amounts (frames) as integers, others (seconds, metres) with one decimal.
std::string amount(double x) {
  return format(x == std::floor(x) ? "%.0f" : "%.1f", x);
}

}  // namespace

Progress::Mode Progress::defaultMode() {
  if (const char* env = std::getenv("LINENAV_PROGRESS")) {
    if (std::strcmp(env, "bar") == 0) return Mode::bar;
    if (std::strcmp(env, "lines") == 0) return Mode::lines;
    if (std::strcmp(env, "off") == 0) return Mode::off;
  }
  const char* term = std::getenv("TERM");
  const bool dumb = term != nullptr && std::strcmp(term, "dumb") == 0;
  return ::isatty(STDERR_FILENO) != 0 && !dumb ? Mode::bar : Mode::lines;
}

Progress::Progress(std::string label, double total, std::string unit, bool enabled)
    : label_(std::move(label)), total_(total), unit_(std::move(unit)), mode_(enabled ? defaultMode() : Mode::off) {}

Progress::~Progress() {
  // Ended early (an error): the last figures say how far it got; nothing if nothing started.
  if (started_) finish(detail_);
}

void Progress::restart(std::string label, double total, std::string unit) {
  if (bar_shown_) {
    drawBar(true);
    std::fputc('\n', stderr);
    bar_shown_ = false;
  }
  label_ = std::move(label);
  total_ = total;
  unit_ = std::move(unit);
  done_ = 0.0;
  detail_.clear();
  started_ = false;
  last_tenth_ = 0;
  finished_ = false;
  start_ = Clock::now();
  last_line_ = start_;
  last_width_ = 0;
}

std::string Progress::figures() const {
  std::string out;
  if (total_ > 0.0) {
    out = format("%3.0f%% (", 100.0 * std::clamp(done_ / total_, 0.0, 1.0));
    out += amount(done_);
    out += '/';
    out += amount(total_);
    out += ' ';
    out += unit_;
    out += ')';
  } else {
    out = amount(done_);
    out += ' ';
    out += unit_;
  }
  if (!detail_.empty()) out += ", " + detail_;
  return out;
}

void Progress::drawBar(bool force) {
  const Clock::time_point now = Clock::now();
  if (!force && bar_shown_ && now - last_draw_ < kBarInterval) return;
  last_draw_ = now;
  std::string line = "\r  " + label_ + " ";
  if (total_ > 0.0) {
    const int filled = static_cast<int>(std::lround(kBarWidth * std::clamp(done_ / total_, 0.0, 1.0)));
    line += '[';
    line.append(static_cast<std::size_t>(filled), '#');
    line.append(static_cast<std::size_t>(kBarWidth - filled), '-');
    line += "] ";
  }
  line += figures();
  const std::size_t width = line.size();
  // Blank what a longer previous line left behind.
  if (width < last_width_) line.append(last_width_ - width, ' ');
  last_width_ = width;
  std::fputs(line.c_str(), stderr);
  std::fflush(stderr);
  bar_shown_ = true;
}

void Progress::printLine() {
  const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
  std::fprintf(stderr, "%s: %s (%.0f s)\n", label_.c_str(), figures().c_str(), seconds);
  std::fflush(stderr);
  last_line_ = Clock::now();
}

void Progress::update(double done, const std::string& detail) {
  if (finished_ || mode_ == Mode::off) return;
  started_ = true;
  done_ = done;
  detail_ = detail;
  if (mode_ == Mode::bar) {
    drawBar(false);
    return;
  }
  if (total_ > 0.0) {
    const int tenth = static_cast<int>(std::floor(10.0 * done_ / total_));
    if (tenth > last_tenth_ && done_ < total_) {
      last_tenth_ = tenth;
      printLine();
    }
  } else if (Clock::now() - last_line_ >= kLineInterval) {
    printLine();
  }
}

void Progress::note(const std::string& message) {
  if (mode_ == Mode::off) return;
  if (mode_ == Mode::bar && bar_shown_) {
    std::fprintf(stderr, "\r%-*s\r", static_cast<int>(last_width_), "");
    last_width_ = 0;
  }
  std::fprintf(stderr, "%s: %s\n", label_.c_str(), message.c_str());
  std::fflush(stderr);
  if (mode_ == Mode::bar && bar_shown_ && !finished_) drawBar(true);
}

void Progress::finish(const std::string& detail) {
  if (finished_) return;
  finished_ = true;
  if (mode_ == Mode::off) return;
  if (!detail.empty()) detail_ = detail;
  if (mode_ == Mode::bar) {
    drawBar(true);
    std::fputc('\n', stderr);
    std::fflush(stderr);
  } else {
    printLine();
  }
}

}  // namespace linenav::tools
