// SPDX-License-Identifier: MIT
// The thread helper pins and names threads, and when real-time scheduling is refused it
// still runs the body at normal priority and says why. Refusal is forced for real in a
// child process: drop CAP_SYS_NICE and CAP_IPC_LOCK, set RLIMIT_RTPRIO and RLIMIT_MEMLOCK
// to 0, then ask for SCHED_FIFO and mlockall.
#include "linenav/core/thread.hpp"

#include <gtest/gtest.h>
#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace linenav::core {
namespace {

// Removes capabilities from the effective, permitted and inheritable sets of this process.
void dropCapabilities(std::initializer_list<int> caps) {
  __user_cap_header_struct header{};
  header.version = _LINUX_CAPABILITY_VERSION_3;
  header.pid = 0;
  __user_cap_data_struct data[2]{};
  ASSERT_EQ(syscall(SYS_capget, &header, data), 0);
  for (int cap : caps) {
    const unsigned word = static_cast<unsigned>(cap) / 32;
    const unsigned bit = 1u << (static_cast<unsigned>(cap) % 32);
    data[word].effective &= ~bit;
    data[word].permitted &= ~bit;
    data[word].inheritable &= ~bit;
  }
  ASSERT_EQ(syscall(SYS_capset, &header, data), 0);
}

TEST(Thread, NamesAndPinsTheThread) {
  ThreadReport report;
  std::atomic<int> cpu_seen{-1};
  char name[16] = {};
  std::jthread t = startThread(
      {"ln-test-stage", 0, std::nullopt},
      [&](std::stop_token) {
        cpu_seen = sched_getcpu();
        pthread_getname_np(pthread_self(), name, sizeof(name));
      },
      &report);
  t.join();
  EXPECT_TRUE(report.pinned);
  EXPECT_EQ(cpu_seen.load(), 0);
  EXPECT_STREQ(name, "ln-test-stage");
  EXPECT_TRUE(report.warning.empty()) << report.warning;
}

TEST(Thread, NonexistentCpuFallsBackToUnpinnedWithAWarning) {
  ThreadReport report;
  std::atomic<bool> ran{false};
  std::jthread t = startThread({"ln-badcpu", 512, std::nullopt}, [&](std::stop_token) { ran = true; }, &report);
  t.join();
  EXPECT_TRUE(ran);
  EXPECT_FALSE(report.pinned);
  EXPECT_NE(report.warning.find("cannot pin to cpu 512"), std::string::npos) << report.warning;
}

TEST(Thread, RealtimeRefusedRunsAtNormalPriorityAndSaysWhy) {
  // Child process so the dropped capabilities do not leak into other tests.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    dropCapabilities({CAP_SYS_NICE, CAP_IPC_LOCK});
    rlimit zero{0, 0};
    setrlimit(RLIMIT_RTPRIO, &zero);
    setrlimit(RLIMIT_MEMLOCK, &zero);
    ThreadReport report;
    std::atomic<int> policy{-1};
    std::jthread t = startThread(
        {"ln-rt", std::nullopt, 50},
        [&](std::stop_token) {
          sched_param p{};
          int pol = -1;
          pthread_getschedparam(pthread_self(), &pol, &p);
          policy = pol;
        },
        &report);
    t.join();
    int code = 0;
    if (report.realtime) code |= 1;                                     // must have been refused
    if (policy.load() != SCHED_OTHER) code |= 2;                        // must run at normal priority
    if (report.warning.find("SCHED_FIFO priority 50 refused") == std::string::npos) code |= 4;
    if (report.warning.find("RLIMIT_RTPRIO 0") == std::string::npos) code |= 8;
    _exit(code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "bits: 1 realtime granted, 2 wrong policy, 4/8 warning text";
}

// AddressSanitizer replaces mlockall with a no-op that reports success, so this test only
// exists in builds without it.
#if !defined(__SANITIZE_ADDRESS__)
TEST(Thread, MemoryLockRefusedReportsWhy) {
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    dropCapabilities({CAP_IPC_LOCK});
    rlimit zero{0, 0};
    setrlimit(RLIMIT_MEMLOCK, &zero);
    const MemoryLockReport mem = lockMemory();
    int code = 0;
    if (mem.locked) code |= 1;
    if (mem.warning.find("mlockall refused") == std::string::npos) code |= 2;
    if (mem.warning.find("RLIMIT_MEMLOCK 0") == std::string::npos) code |= 4;
    _exit(code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "bits: 1 mlock granted, 2/4 warning text";
}
#endif

}  // namespace
}  // namespace linenav::core
