// SPDX-License-Identifier: MIT
// Clock helpers: nanosecond round trips, deadline arithmetic, and that a periodic timer
// ticks at absolute times (checked on the tick values it returns, not on wall-clock luck).
#include "linenav/core/clock.hpp"

#include <gtest/gtest.h>

namespace linenav::core {
namespace {

using namespace std::chrono_literals;

TEST(Clock, NanosecondRoundTrip) {
  const Timestamp t = now();
  EXPECT_EQ(fromNs(toNs(t)), t);
  EXPECT_DOUBLE_EQ(toSeconds(fromSeconds(0.25)), 0.25);
}

TEST(Clock, DeadlineArithmetic) {
  const Timestamp origin = fromNs(1'000'000'000);
  const Deadline d{origin, fromSeconds(1.0 / 6.0)};
  EXPECT_EQ(toNs(d.at()), 1'000'000'000 + 166'666'666);
  EXPECT_FALSE(d.missed(origin + 166ms));
  EXPECT_TRUE(d.missed(origin + 167ms));
  EXPECT_EQ(d.remaining(origin + 100ms), d.budget - 100ms);
}

TEST(Clock, SleepUntilReturnsNoEarlierThanTheDeadline) {
  const Timestamp target = now() + 5ms;
  sleepUntil(target);
  EXPECT_GE(now(), target);
}

TEST(Clock, PeriodicTimerTicksAreExactMultiplesOfThePeriod) {
  const Timestamp start = now();
  PeriodicTimer timer(2ms, start);
  Timestamp previous = start;
  for (int k = 1; k <= 10; ++k) {
    const Timestamp tick = timer.wait();
    // On a loaded machine a tick may be skipped, but every tick stays on the grid.
    EXPECT_EQ((tick - start) % 2ms, 0ns) << "tick " << k;
    EXPECT_GT(tick, previous);
    EXPECT_GE(now(), tick);
    previous = tick;
  }
}

TEST(Clock, PeriodicTimerSkipsTicksItWasTooLateFor) {
  const Timestamp start = now();
  PeriodicTimer timer(1ms, start);
  sleepUntil(start + 10500us);  // miss ticks 1..10 on purpose
  const Timestamp first = timer.wait();
  EXPECT_EQ(first, start + 1ms);  // the overdue tick fires once, not ten times
  EXPECT_GE(timer.overruns(), 9u);
  EXPECT_GT(timer.nextTick(), now() - 1ms);
}

}  // namespace
}  // namespace linenav::core
