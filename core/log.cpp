// SPDX-License-Identifier: MIT
// spdlog sinks for console, journald and rotating file; see log.hpp.
#include "linenav/core/log.hpp"

#include <spdlog/async.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/rotating_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <sys/stat.h>

#include <cstdlib>
#include <cstdio>
#include <vector>

namespace linenav::core {

namespace {

// sd-daemon(3) priority prefixes so journald files each line at the right level.
class JournalFormatterFlag : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    static constexpr const char* kPrefix[] = {"<7>", "<7>", "<6>", "<4>", "<3>", "<2>", "<6>"};
    const auto level = static_cast<std::size_t>(msg.level);
    const char* p = kPrefix[level < 7 ? level : 6];
    dest.append(p, p + 3);
  }
  [[nodiscard]] std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JournalFormatterFlag>();
  }
};

}  // namespace

bool runningUnderJournal() {
  const char* stream = std::getenv("JOURNAL_STREAM");
  if (stream == nullptr) return false;
  // JOURNAL_STREAM is "device:inode" of the journal socket; it must match our stderr,
  // or we inherited it from a parent while writing somewhere else.
  struct stat st {};
  if (fstat(fileno(stderr), &st) != 0) return false;
  unsigned long long dev = 0;
  unsigned long long ino = 0;
  if (std::sscanf(stream, "%llu:%llu", &dev, &ino) != 2) return false;
  return dev == static_cast<unsigned long long>(st.st_dev) && ino == static_cast<unsigned long long>(st.st_ino);
}

void setupLogging(const LogOptions& options) {
  const bool journal = options.sink == "journal" || (options.sink == "auto" && runningUnderJournal());
  std::vector<spdlog::sink_ptr> sinks;
  if (journal) {
    auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<JournalFormatterFlag>('*').set_pattern("%*%v");
    sink->set_formatter(std::move(formatter));
    sinks.push_back(sink);
  } else {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    sink->set_pattern("%H:%M:%S.%e %^%-5l%$ %v");
    sinks.push_back(sink);
  }
  if (!options.file.empty()) {
    auto sink = std::make_shared<spdlog::sinks::rotating_file_sink_mt>(
        options.file, static_cast<std::size_t>(options.file_max_mb) * 1024 * 1024,
        static_cast<std::size_t>(options.file_count));
    sink->set_pattern("%Y-%m-%dT%H:%M:%S.%f %l [%t] %v");
    sinks.push_back(sink);
  }

  std::shared_ptr<spdlog::logger> logger;
  if (options.async) {
    if (!spdlog::thread_pool()) {
      spdlog::init_thread_pool(8192, 1);
    }
    // overrun_oldest: a burst of log lines never blocks a pipeline thread.
    logger = std::make_shared<spdlog::async_logger>(options.name, sinks.begin(), sinks.end(), spdlog::thread_pool(),
                                                    spdlog::async_overflow_policy::overrun_oldest);
  } else {
    logger = std::make_shared<spdlog::logger>(options.name, sinks.begin(), sinks.end());
  }
  logger->set_level(spdlog::level::from_str(options.level));
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
}

}  // namespace linenav::core
