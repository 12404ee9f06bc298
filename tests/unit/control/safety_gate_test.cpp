// SPDX-License-Identifier: MIT
// SafetyGate: commands after their deadline, under a latched stop, or not finite become
// (0, 0), and each refusal is counted by cause.
#include "linenav/control/safety_gate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

namespace linenav::control {
namespace {

using namespace std::chrono_literals;

const core::Timestamp kCapture = core::fromNs(5'000'000'000);
const core::Deadline kDeadline{kCapture, core::fromSeconds(1.0 / 6.0)};
const core::VelocityCommand kCommand{0.15, -0.2};

TEST(SafetyGate, PassesACommandUpToItsDeadline) {
  SafetyGate gate;
  GateOutput out = gate.admit(kCommand, kDeadline, kCapture + 50ms);
  EXPECT_TRUE(out.passed());
  EXPECT_EQ(out.command.v, 0.15);
  EXPECT_EQ(out.command.omega, -0.2);
  out = gate.admit(kCommand, kDeadline, kDeadline.at());  // exactly on time
  EXPECT_TRUE(out.passed());
  EXPECT_EQ(gate.counters().passed, 2u);
  EXPECT_EQ(gate.counters().refused(), 0u);
}

TEST(SafetyGate, RefusesACommandComputedAfterItsDeadline) {
  SafetyGate gate;
  const GateOutput out = gate.admit(kCommand, kDeadline, kDeadline.at() + 1ns);
  EXPECT_EQ(out.verdict, GateVerdict::refused_late);
  EXPECT_EQ(out.command.v, 0.0);
  EXPECT_EQ(out.command.omega, 0.0);
  // A default deadline (no capture time) is long past: refused too.
  EXPECT_EQ(gate.admit(kCommand, core::Deadline{}, kCapture).verdict, GateVerdict::refused_late);
  EXPECT_EQ(gate.counters().refused_late, 2u);
  EXPECT_EQ(gate.counters().passed, 0u);
  // Lateness is per command: the next fresh one passes.
  EXPECT_TRUE(gate.admit(kCommand, kDeadline, kCapture + 10ms).passed());
}

TEST(SafetyGate, LatchedStopRefusesEverythingUntilReleasedAndKeepsTheFirstReason) {
  SafetyGate gate;
  gate.latchStop(StopReason::watchdog);
  gate.latchStop(StopReason::end_of_map);
  EXPECT_TRUE(gate.latched());
  EXPECT_EQ(gate.reason(), StopReason::watchdog);
  for (int k = 0; k < 5; ++k) {
    const GateOutput out = gate.admit(kCommand, kDeadline, kCapture + 10ms);
    EXPECT_EQ(out.verdict, GateVerdict::refused_latched);
    EXPECT_EQ(out.command.v, 0.0);
    EXPECT_EQ(out.command.omega, 0.0);
  }
  // Latched wins over late.
  EXPECT_EQ(gate.admit(kCommand, kDeadline, kDeadline.at() + 1s).verdict, GateVerdict::refused_latched);
  EXPECT_EQ(gate.counters().refused_latched, 6u);
  gate.release();
  EXPECT_FALSE(gate.latched());
  EXPECT_EQ(gate.reason(), StopReason::none);
  EXPECT_TRUE(gate.admit(kCommand, kDeadline, kCapture + 10ms).passed());
  gate.latchStop(StopReason::none);  // a stop without a reason is still a stop
  EXPECT_EQ(gate.reason(), StopReason::operator_request);
}

TEST(SafetyGate, RefusesANonFiniteCommand) {
  SafetyGate gate;
  EXPECT_EQ(gate.admit({std::nan(""), 0.0}, kDeadline, kCapture).verdict, GateVerdict::refused_invalid);
  EXPECT_EQ(gate.admit({0.1, INFINITY}, kDeadline, kCapture).verdict, GateVerdict::refused_invalid);
  EXPECT_EQ(gate.counters().refused_invalid, 2u);
}

TEST(SafetyGate, AStopLatchedByAnotherThreadIsSeenByTheNextAdmit) {
  SafetyGate gate;
  EXPECT_TRUE(gate.admit(kCommand, kDeadline, kCapture).passed());
  std::thread watchdog([&gate] { gate.latchStop(StopReason::watchdog); });
  watchdog.join();
  EXPECT_EQ(gate.admit(kCommand, kDeadline, kCapture).verdict, GateVerdict::refused_latched);
  EXPECT_STREQ(toString(gate.reason()), "watchdog");
}

}  // namespace
}  // namespace linenav::control
