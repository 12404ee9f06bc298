// SPDX-License-Identifier: MIT
// The message a config text is refused with, or "no error": for the tests of the config's
// checks, which compare the exact message.
#pragma once

#include <string>

#include "linenav/core/config.hpp"

namespace linenav::test {

[[nodiscard]] inline std::string errorOf(const std::string& yaml) {
  try {
    (void)core::parseConfig(yaml, "test.yaml");
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace linenav::test
