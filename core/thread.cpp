// SPDX-License-Identifier: MIT
// Thread pinning, SCHED_FIFO and mlockall with graceful fallback; see thread.hpp.
#include "linenav/core/thread.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <future>

namespace linenav::core {

namespace {

std::string errnoText(int err) { return std::string(std::strerror(err)); }

}  // namespace

ThreadReport configureCurrentThread(const ThreadOptions& options) {
  ThreadReport report;
  std::string warnings;
  auto warn = [&warnings](const std::string& text) {
    if (!warnings.empty()) warnings += "; ";
    warnings += text;
  };

  if (!options.name.empty()) {
    const std::string shortName = options.name.substr(0, 15);
    pthread_setname_np(pthread_self(), shortName.c_str());
  }

  if (options.cpu) {
    const int cpu = *options.cpu;
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
      warn("cpu " + std::to_string(cpu) + " is out of range; thread left unpinned");
    } else {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
      if (rc == 0) {
        report.pinned = true;
      } else {
        warn("cannot pin to cpu " + std::to_string(cpu) + " (" + errnoText(rc) + "); thread left unpinned");
      }
    }
  }

  if (options.fifo_priority) {
    sched_param param{};
    param.sched_priority = *options.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      report.realtime = true;
    } else {
      rlimit limit{};
      getrlimit(RLIMIT_RTPRIO, &limit);
      warn("SCHED_FIFO priority " + std::to_string(*options.fifo_priority) + " refused (" + errnoText(rc) +
           ", RLIMIT_RTPRIO " + std::to_string(limit.rlim_cur) +
           "; grant CAP_SYS_NICE or LimitRTPRIO); running at normal priority");
    }
  }
  report.warning = std::move(warnings);
  return report;
}

std::jthread startThread(const ThreadOptions& options, std::function<void(std::stop_token)> body,
                         ThreadReport* report) {
  std::promise<ThreadReport> configured;
  std::future<ThreadReport> result = configured.get_future();
  std::jthread thread([options, body = std::move(body), &configured](std::stop_token stop) mutable {
    configured.set_value(configureCurrentThread(options));
    body(std::move(stop));
  });
  ThreadReport got = result.get();
  if (report != nullptr) {
    *report = std::move(got);
  }
  return thread;
}

MemoryLockReport lockMemory() {
  MemoryLockReport report;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report.locked = true;
    return report;
  }
  const int err = errno;
  rlimit limit{};
  getrlimit(RLIMIT_MEMLOCK, &limit);
  report.warning = "mlockall refused (" + errnoText(err) + ", RLIMIT_MEMLOCK " +
                   (limit.rlim_cur == RLIM_INFINITY ? std::string("unlimited") : std::to_string(limit.rlim_cur)) +
                   "; set LimitMEMLOCK=infinity); memory may page";
  return report;
}

}  // namespace linenav::core
