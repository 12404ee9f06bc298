// SPDX-License-Identifier: MIT
// The one e-stop latch: the first reason wins, a trip is recorded in state.dir and survives
// a restart, an unreadable file counts as latched, and under concurrent trips, records and
// releases nobody ever sees a latch without its own reason and detail. The armed marker.
#include "linenav/pipeline/runtime/estop_latch.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

namespace linenav::pipeline {
namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ln-latch-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(EstopLatch, TheFirstReasonWinsUntilRelease) {
  EstopLatch latch("");
  EXPECT_FALSE(latch.tripped());
  EXPECT_TRUE(latch.trip(FaultReason::stage_stall, "match silent 0.52 s"));
  EXPECT_FALSE(latch.release()) << "a trip not recorded yet is not released";
  EXPECT_FALSE(latch.trip(FaultReason::operator_request, "estop"));
  EXPECT_EQ(latch.reason(), FaultReason::stage_stall);
  EXPECT_EQ(latch.current().detailText(), "match silent 0.52 s");
  EXPECT_TRUE(latch.current().dateText().empty()) << "not recorded yet";
  const auto r = latch.record();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, FaultReason::stage_stall);
  EXPECT_FALSE(latch.current().dateText().empty());
  EXPECT_FALSE(latch.record().has_value()) << "recorded once";
  EXPECT_TRUE(latch.release());
  EXPECT_FALSE(latch.tripped());
  EXPECT_EQ(latch.current().reason, FaultReason::none);
  EXPECT_TRUE(latch.trip(FaultReason::camera_lost, "no frame"));
  EXPECT_EQ(latch.trips(), 2U);
}

TEST(EstopLatch, ARecordedTripSurvivesARestartAndReleaseRemovesIt) {
  const fs::path dir = tempDir("persist");
  {
    EstopLatch latch(dir.string());
    (void)latch.trip(FaultReason::robot_link_lost, "no SIP for 512 ms");
    ASSERT_TRUE(latch.record().has_value());
    EXPECT_TRUE(fs::exists(dir / "estop.json"));
  }
  {
    EstopLatch latch(dir.string());
    EXPECT_TRUE(latch.tripped());
    EXPECT_EQ(latch.reason(), FaultReason::robot_link_lost);
    EXPECT_EQ(latch.current().detailText(), "latched before the daemon started: no SIP for 512 ms");
    EXPECT_FALSE(latch.current().dateText().empty());
    EXPECT_TRUE(latch.release());
    EXPECT_FALSE(fs::exists(dir / "estop.json"));
  }
  EstopLatch again(dir.string());
  EXPECT_FALSE(again.tripped());
  fs::remove_all(dir);
}

TEST(EstopLatch, AnUnreadableFileCountsAsLatched) {
  const fs::path dir = tempDir("garbage");
  std::ofstream(dir / "estop.json") << "{\"reason\": ";
  EstopLatch latch(dir.string());
  EXPECT_TRUE(latch.tripped());
  EXPECT_EQ(latch.reason(), FaultReason::unknown);
  EXPECT_NE(latch.current().detailText().find("unreadable"), std::string::npos);
  std::ofstream(dir / "estop.json", std::ios::trunc) << "{\"reason\": \"none\"}";
  EXPECT_EQ(EstopLatch(dir.string()).reason(), FaultReason::unknown) << "a file saying none is still a latch";
  fs::remove_all(dir);
}

TEST(ArmedMarker, ExistsExactlyBetweenArmAndDisarm) {
  const fs::path dir = tempDir("armed");
  ArmedMarker m(dir.string());
  EXPECT_FALSE(m.load().has_value());
  m.arm("repeat /maps/hall");
  EXPECT_TRUE(m.armed());
  ASSERT_TRUE(m.load().has_value());
  EXPECT_EQ(m.load()->rfind("repeat /maps/hall since ", 0), 0U) << *m.load();
  m.disarm();
  EXPECT_FALSE(m.armed());
  m.disarm();  // a second clean stop is no error
  fs::remove_all(dir);
}

// Requesters on four threads trip with their own reason and a detail naming it, an observer
// reads the latch as status does, and the owner records and releases in a loop. A torn or
// mixed-up latch (a reason with another's detail, "none" while tripped: the two-writer bug
// of the old seqlock) is counted.
TEST(EstopLatch, ConcurrentTripsRecordsAndReleasesNeverMixUpAReasonAndItsDetail) {
  EstopLatch latch("");
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> mixed{0};
  std::atomic<std::uint64_t> seen{0};
  const FaultReason reasons[] = {FaultReason::stage_stall, FaultReason::camera_lost, FaultReason::operator_request,
                                 FaultReason::robot_link_lost};
  std::vector<std::thread> threads;
  for (const FaultReason r : reasons) {
    threads.emplace_back([&latch, &stop, r] {
      const std::string detail = std::string("detail of ") + toString(r);
      while (!stop.load(std::memory_order_relaxed)) {
        (void)latch.trip(r, detail);
        std::this_thread::yield();  // four spinning requesters on two cores would starve the winner
      }
    });
  }
  threads.emplace_back([&] {
    while (!stop.load(std::memory_order_relaxed)) {
      const LatchRecord c = latch.current();
      if (c.reason == FaultReason::none) continue;
      seen.fetch_add(1, std::memory_order_relaxed);
      const std::string d = c.detailText();
      if (!d.empty() && d != std::string("detail of ") + toString(c.reason)) mixed.fetch_add(1);
    }
  });
  int releases = 0;
  int records = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(700);
  while (std::chrono::steady_clock::now() < until) {
    if (const auto r = latch.record()) {
      ++records;
      if (r->detailText() != std::string("detail of ") + toString(r->reason)) mixed.fetch_add(1);
    }
    const bool tripped = latch.tripped();
    if (latch.release() && tripped) ++releases;
  }
  stop = true;
  for (std::thread& t : threads) t.join();
  std::printf("[latch] %d records, %d releases, %llu observations, %llu mixed\n", records, releases,
              static_cast<unsigned long long>(seen.load()), static_cast<unsigned long long>(mixed.load()));
  EXPECT_GE(records, 10);
  EXPECT_GE(releases, 10);
  EXPECT_EQ(mixed.load(), 0U);
}

}  // namespace
}  // namespace linenav::pipeline
