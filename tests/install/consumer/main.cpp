// SPDX-License-Identifier: MIT
// Uses a ring and the config loader through the installed headers and libraries.
#include <linenav/core/config.hpp>
#include <linenav/core/spsc_ring.hpp>

#include <cstdio>

int main() {
  linenav::core::SpscRing<int> ring(4);
  if (!ring.tryPush(41)) return 1;
  auto v = ring.tryPop();
  const auto config = linenav::core::parseConfig("control: {lambda: 0.7}\n", "consumer.yaml");
  if (!v || *v != 41 || config.control.lambda != 0.7) return 2;
  std::printf("consumer: ring ok\n");
  return 0;
}
