// SPDX-License-Identifier: MIT
// The names of an enum's values (core/enum_names.hpp), through the navigation state's table.
#include "linenav/core/enum_names.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "linenav/core/nav_state.hpp"

namespace linenav::core {
namespace {

// Every value of an enum with a name table has its own name, which parses back to it.
TEST(EnumNames, EveryNavigationStateHasADistinctNameThatParsesBack) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < kNavStateNames.size(); ++i) {
    const auto s = static_cast<NavState>(i);
    const std::string name = toString(s);
    EXPECT_TRUE(seen.insert(name).second) << name << " twice";
    EXPECT_EQ(kNavStateNames.parse(name), s) << name;
  }
  EXPECT_EQ(std::string(toString(static_cast<NavState>(200))), "unknown");
  EXPECT_FALSE(kNavStateNames.parse("tracking").has_value());
  EXPECT_FALSE(kNavStateNames.parse("").has_value());
}

}  // namespace
}  // namespace linenav::core
