// SPDX-License-Identifier: MIT
// Starting pipeline threads the way a real-time stage needs them: named, pinned to a CPU,
// optionally SCHED_FIFO. When the OS refuses real-time scheduling (no CAP_SYS_NICE,
// RLIMIT_RTPRIO of 0, a cgroup without an RT budget) or the CPU does not exist, the thread
// still runs, at normal priority or unpinned, and the refusal is reported once in the
// returned ThreadReport (and logged once by the caller) instead of failing the start.
#pragma once

#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>

namespace linenav::core {

struct ThreadOptions {
  std::string name;                 // at most 15 characters are kept (pthread limit)
  std::optional<int> cpu;           // pin to this CPU, if set
  std::optional<int> fifo_priority; // SCHED_FIFO 1..99, if set
};

// What the new thread got, filled in by the thread itself before it runs the body.
struct ThreadReport {
  bool pinned = false;
  bool realtime = false;
  std::string warning;  // empty when everything asked for was granted
};

// Applies options to the calling thread. Exposed so the main thread (and tests) can use it.
ThreadReport configureCurrentThread(const ThreadOptions& options);

// Starts a jthread running body(stop_token) after configureCurrentThread; waits until the
// thread has configured itself so the report is complete on return.
std::jthread startThread(const ThreadOptions& options, std::function<void(std::stop_token)> body,
                         ThreadReport* report = nullptr);

// mlockall(MCL_CURRENT | MCL_FUTURE) so page faults do not stall a stage; the same
// fallback: on refusal the process runs unlocked and the report says why.
struct MemoryLockReport {
  bool locked = false;
  std::string warning;
};
MemoryLockReport lockMemory();

}  // namespace linenav::core
