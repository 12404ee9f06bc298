// SPDX-License-Identifier: MIT
// Waiting in tests for something another thread does: poll a predicate until it holds or
// a timeout passes. Returns whether it held (checked once more at the timeout), so a test
// asserts on the result instead of sleeping a guessed time.
#pragma once

#include <chrono>
#include <thread>

#include "linenav/core/clock.hpp"

namespace linenav::test {

template <typename Pred>
[[nodiscard]] bool waitFor(Pred&& pred, core::Duration timeout, core::Duration poll = std::chrono::milliseconds(1)) {
  const core::Timestamp until = core::now() + timeout;
  while (core::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(poll);
  }
  return pred();
}

}  // namespace linenav::test
