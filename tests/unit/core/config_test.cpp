// Config loading: defaults, the shipped conf/linenavd.yaml, and the exact error messages
// for an unknown key, a wrong type and an out-of-range value.
#include "linenav/core/config.hpp"

#include <gtest/gtest.h>

#include <string>

namespace linenav::core {
namespace {

std::string errorOf(const std::string& yaml) {
  try {
    (void)parseConfig(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Config, EmptyFileGivesDefaults) {
  const DaemonConfig c = parseConfig("", "empty.yaml");
  EXPECT_EQ(c.camera.uri, "sim:corridor");
  EXPECT_DOUBLE_EQ(c.pipeline.deadline_s, 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(c.control.h1 + c.control.h2, 1.0);
  EXPECT_EQ(c.navigation.min_three_view_matches, 30);
  EXPECT_FALSE(c.pipeline.acquire.cpu.has_value());
}

TEST(Config, ShippedConfigLoadsAndSetsValues) {
  // Tests run from the source root (see linenav_add_gtest).
  const DaemonConfig c = loadConfig("conf/linenavd.yaml");
  EXPECT_EQ(c.robot.port, "/dev/ttyS0");
  EXPECT_EQ(c.pipeline.acquire.cpu, 0);
  EXPECT_EQ(c.pipeline.match.cpu, 1);
  EXPECT_DOUBLE_EQ(c.control.lambda, 1.5);
}

TEST(Config, ValuesAreRead) {
  const DaemonConfig c = parseConfig(
      "control:\n  lambda: 0.8\n  h1: 0.5\n  h2: 0.5\npipeline:\n  threads:\n    match: {cpu: 1, priority: 40}\n",
      "t.yaml");
  EXPECT_DOUBLE_EQ(c.control.lambda, 0.8);
  EXPECT_EQ(c.pipeline.match.cpu, 1);
  EXPECT_EQ(c.pipeline.match.priority, 40);
}

TEST(Config, UnknownKeyNamesFileLineAndKeyPath) {
  EXPECT_EQ(errorOf("control:\n  lamda: 0.4\n"),
            "test.yaml:2: control.lamda: unknown key (known here: accel, camera_offset, epsilon, h1, h2, j_a_min, lambda, "
            "lateral_gain, max_omega, max_v, min_three_view_lines, outlier_k, turn_exit_fraction, turn_hold_s, turn_omega, "
            "two_view_h2, v_straight, v_turn)");
  EXPECT_EQ(errorOf("controll: {}\n").substr(0, 31), "test.yaml:1: controll: unknown ");
}

TEST(Config, WrongTypeNamesExpectedType) {
  EXPECT_EQ(errorOf("control:\n  lambda: fast\n"), "test.yaml:2: control.lambda = fast: expected a number");
  EXPECT_EQ(errorOf("pipeline:\n  ring_capacity: 8.5\n"),
            "test.yaml:2: pipeline.ring_capacity = 8.5: expected an integer");
  EXPECT_EQ(errorOf("camera:\n  undistort: maybe\n"), "test.yaml:2: camera.undistort = maybe: expected true or false");
  EXPECT_EQ(errorOf("control: 3\n"), "test.yaml:1: control = 3: expected a mapping");
}

TEST(Config, OutOfRangeValueSaysWhatIsAllowed) {
  EXPECT_EQ(errorOf("control:\n  lambda: -0.4\n"), "test.yaml:2: control.lambda = -0.4: must be > 0");
  EXPECT_EQ(errorOf("pipeline:\n  ring_capacity: 6\n"),
            "test.yaml:2: pipeline.ring_capacity = 6: must be a power of two in [2, 1024]");
  EXPECT_EQ(errorOf("pipeline:\n  threads:\n    acquire: {priority: 120}\n"),
            "test.yaml:3: pipeline.threads.acquire.priority = 120: must be in [1, 99]");
  EXPECT_EQ(errorOf("log:\n  level: loud\n"),
            "test.yaml:2: log.level = loud: must be one of: trace, debug, info, warn, error, critical, off");
}

TEST(Config, CrossFieldRulesAreChecked) {
  EXPECT_EQ(errorOf("control:\n  h1: 0.7\n  h2: 0.7\n"),
            "test.yaml:3: control.h2: h1 + h2 must be 1 (eq. 14), got 1.400000");
}

TEST(Config, MissingFileAndSyntaxErrorsAreClear) {
  try {
    (void)loadConfig("/nonexistent/linenavd.yaml");
    FAIL() << "expected an error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/linenavd.yaml: cannot open file");
  }
  EXPECT_EQ(errorOf("control: [1, 2\n").substr(0, 31), "test.yaml:2: YAML syntax error:");
}

}  // namespace
}  // namespace linenav::core
