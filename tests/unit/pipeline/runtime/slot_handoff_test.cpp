// SPDX-License-Identifier: MIT
// The hand-off of feature sets from the extract stage to the match stage (slot_handoff.hpp):
// slots lent once, the freshest taken and the stale ones given back, starvation counted,
// sequence numbers in order; and a producer/consumer stress in which the payload check
// fails if a slot is ever written while the consumer holds it (TSan sees it too).
#include "linenav/pipeline/runtime/slot_handoff.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <set>
#include <thread>

namespace linenav::pipeline {
namespace {

struct Words {
  std::array<std::uint64_t, 16> w{};
  void fill(std::uint64_t v) noexcept { w.fill(v); }
  [[nodiscard]] bool all(std::uint64_t v) const noexcept {
    for (std::uint64_t x : w) {
      if (x != v) return false;
    }
    return true;
  }
};
struct Seq {
  std::uint64_t seq = 0;
};
using Handoff = SlotHandoff<Words, Seq, 4>;

TEST(SlotHandoff, LendsEverySlotOnceThenStarvesAndCountsIt) {
  Handoff h;
  EXPECT_EQ(h.freeNow(), 4u);
  std::set<std::uint32_t> lent;
  for (int i = 0; i < 4; ++i) {
    const auto s = h.claim();
    ASSERT_TRUE(s.has_value());
    EXPECT_LT(*s, 4u);
    EXPECT_TRUE(lent.insert(*s).second) << "slot " << *s << " lent twice";
  }
  EXPECT_FALSE(h.claim().has_value());
  EXPECT_FALSE(h.claim().has_value());
  EXPECT_EQ(h.starved(), 2u);
  EXPECT_FALSE(h.takeLatest().has_value()) << "nothing was published";
}

TEST(SlotHandoff, TheConsumerTakesTheFreshestAndTheStaleSlotsComeBackFree) {
  Handoff h;
  std::array<std::uint32_t, 3> slots{};
  for (std::uint64_t i = 0; i < 3; ++i) {
    slots[i] = *h.claim();
    h.payload(slots[i]).fill(i + 1);
    h.publish(slots[i], Seq{i + 1});
  }
  EXPECT_EQ(h.freeNow(), 1u);
  EXPECT_EQ(h.readyNow(), 3u);
  const auto t = h.takeLatest();
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->meta.seq, 3u);
  EXPECT_EQ(t->slot, slots[2]);
  EXPECT_EQ(t->skipped, 2u);
  EXPECT_TRUE(h.payload(t->slot).all(3));
  EXPECT_EQ(h.skipped(), 2u);
  EXPECT_EQ(h.readyNow(), 0u);
  EXPECT_EQ(h.freeNow(), 3u) << "the two skipped slots are free again, the taken one is held";
  h.giveBack(t->slot);
  EXPECT_EQ(h.freeNow(), 4u);
  EXPECT_FALSE(h.takeLatest().has_value());
}

TEST(SlotHandoff, OneAtATimeEveryItemArrivesInOrderAcrossManyWrapArounds) {
  Handoff h;
  for (std::uint64_t i = 1; i <= 1000; ++i) {
    const auto s = h.claim();
    ASSERT_TRUE(s.has_value()) << "at " << i;
    h.payload(*s).fill(i);
    h.publish(*s, Seq{i});
    const auto t = h.takeLatest();
    ASSERT_TRUE(t.has_value());
    ASSERT_EQ(t->meta.seq, i);
    ASSERT_EQ(t->skipped, 0u);
    ASSERT_TRUE(h.payload(t->slot).all(i));
    h.giveBack(t->slot);
  }
  EXPECT_EQ(h.skipped(), 0u);
  EXPECT_EQ(h.starved(), 0u);
  EXPECT_EQ(h.freeNow(), 4u);
}

// The producer publishes 20000 numbered payloads as fast as slots come free; the consumer
// takes the freshest, sometimes holding it a while (as the match stage does), and checks
// that sequence numbers only grow and that the payload is the one published with them:
// a slot handed out twice, or a stale slot not given back, breaks one of the checks (or
// starves the producer, which gives up after 10 s without progress and fails the test).
TEST(SlotHandoffStress, EveryPublishedItemIsTakenOrSkippedOnceAndNoPayloadIsTorn) {
  constexpr std::uint64_t kItems = 20000;
  Handoff h;
  std::atomic<bool> producer_done{false};
  std::atomic<bool> producer_gave_up{false};
  std::thread producer([&] {
    auto last_progress = std::chrono::steady_clock::now();
    for (std::uint64_t i = 1; i <= kItems;) {
      const auto s = h.claim();
      if (!s) {
        if (std::chrono::steady_clock::now() - last_progress > std::chrono::seconds(10)) {
          producer_gave_up = true;
          break;
        }
        std::this_thread::yield();
        continue;
      }
      h.payload(*s).fill(i);
      h.publish(*s, Seq{i});
      last_progress = std::chrono::steady_clock::now();
      ++i;
    }
    producer_done = true;
  });

  std::uint64_t last = 0;
  std::uint64_t taken = 0;
  std::uint64_t skipped = 0;
  std::uint64_t taken_while_producing = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t torn = 0;
  std::uint64_t spin = 0;
  const auto consume = [&] {
    const auto t = h.takeLatest();
    if (!t) return false;
    if (t->meta.seq <= last) ++out_of_order;
    last = t->meta.seq;
    ++taken;
    skipped += t->skipped;
    if (!producer_done.load(std::memory_order_relaxed)) ++taken_while_producing;
    // Hold the slot now and then, so the producer fills the others meanwhile.
    if (taken % 7 == 0) {
      for (int k = 0; k < 200; ++k) spin += static_cast<std::uint64_t>(k) ^ last;
    }
    if (!h.payload(t->slot).all(t->meta.seq)) ++torn;
    h.giveBack(t->slot);
    return true;
  };
  while (!producer_done.load(std::memory_order_acquire)) {
    if (!consume()) std::this_thread::yield();
  }
  producer.join();
  while (consume()) {
  }

  EXPECT_FALSE(producer_gave_up) << "starved: slots were not given back";
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(torn, 0u) << "a payload changed while the consumer held its slot";
  EXPECT_EQ(last, kItems) << "the last item published is the last taken";
  EXPECT_EQ(taken + skipped, kItems) << "taken " << taken << " skipped " << skipped;
  EXPECT_EQ(skipped, h.skipped());
  EXPECT_EQ(h.freeNow(), 4u) << "every slot is free at the end";
  EXPECT_EQ(h.readyNow(), 0u);
  // The threads really overlapped: items were taken while the producer was still running.
  EXPECT_GT(taken_while_producing, 0u);
  RecordProperty("taken", static_cast<int>(taken));
  RecordProperty("skipped", static_cast<int>(skipped));
  RecordProperty("starved", static_cast<int>(h.starved()));
  asm volatile("" : : "r"(spin) : "memory");  // the hold loop is not optimised away
}

}  // namespace
}  // namespace linenav::pipeline
