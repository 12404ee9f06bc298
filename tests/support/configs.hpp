// SPDX-License-Identifier: MIT
// The configurations whose values a default-constructed object must have: the shipped
// conf/linenavd.yaml and an empty file (every key at its default). Tests run from the
// source root (linenav_add_gtest), where conf/ is found.
#pragma once

#include <vector>

#include "linenav/core/config.hpp"

namespace linenav::test {

[[nodiscard]] inline std::vector<core::DaemonConfig> shippedAndEmptyConfigs() {
  return {core::loadConfig("conf/linenavd.yaml"), core::parseConfig("", "empty.yaml")};
}

}  // namespace linenav::test
