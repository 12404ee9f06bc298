// SPDX-License-Identifier: MIT
// Config loading: defaults, the shipped conf/linenavd.yaml, and the exact error messages
// for an unknown key, a wrong type and an out-of-range value, and one test per hole that
// yaml-cpp or the old ranges let through (non-finite numbers, absurd timeouts, a CPU the
// machine lacks, duplicate keys, an unclosed quote, a link timeout below the command period).
#include "linenav/core/config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "linenav/tests/support/config_error.hpp"

namespace linenav::core {
namespace {

using test::errorOf;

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
  // The robot port's I/O thread runs above every stage when its priority is left out.
  EXPECT_EQ(c.robot.io_thread.priority, 41);
  EXPECT_FALSE(parseConfig("", "t.yaml").robot.io_thread.priority.has_value());
}

TEST(Config, UnknownKeyNamesFileLineAndKeyPath) {
  EXPECT_EQ(
      errorOf("control:\n  lamda: 0.4\n"),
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
  EXPECT_EQ(errorOf("control:\n  lambda: -0.4\n"), "test.yaml:2: control.lambda = -0.4: must be in (0, 100]");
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
  EXPECT_EQ(errorOf("robot:\n  io_thread: {priority: 60}\npipeline:\n  threads:\n    watchdog: {priority: 80}\n"),
            "test.yaml:2: robot.io_thread.priority: must be above every pipeline.threads priority (80)");
  EXPECT_EQ(errorOf("pipeline:\n  threads:\n    watchdog: {priority: 99}\n"),
            "test.yaml: robot.io_thread.priority: cannot be above a pipeline.threads priority of 99: lower the "
            "stages' priorities");
}

TEST(Config, TheObstacleSectionIsReadAndCheckedKeyByKey) {
  const DaemonConfig c =
      parseConfig("obstacle:\n  enabled: false\n  stop_distance: 0.6\n  slow_distance: 1.5\n", "t.yaml");
  EXPECT_FALSE(c.obstacle.enabled);
  EXPECT_DOUBLE_EQ(c.obstacle.stop_distance, 0.6);
  EXPECT_DOUBLE_EQ(c.obstacle.slow_distance, 1.5);
  EXPECT_EQ(errorOf("obstacle:\n  stop_distance: 0\n"), "test.yaml:2: obstacle.stop_distance = 0: must be in (0, 5]");
  EXPECT_EQ(errorOf("obstacle:\n  silent_timeout_s: .inf\n"),
            "test.yaml:2: obstacle.silent_timeout_s = .inf: expected a finite number");
  EXPECT_EQ(errorOf("obstacle:\n  cone_spread: 1.5\n"), "test.yaml:2: obstacle.cone_spread = 1.5: must be in [0, 1]");
  EXPECT_EQ(errorOf("obstacle:\n  slow_distance: 0.4\n"),
            "test.yaml:2: obstacle.slow_distance: 0.4 m must be more than obstacle.stop_distance (0.45 m)");
  EXPECT_EQ(errorOf("obstacle:\n  stop_distanse: 0.5\n").substr(0, 50),
            "test.yaml:2: obstacle.stop_distanse: unknown key (");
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

TEST(Config, NonFiniteNumbersAreRefusedForEveryTimeout) {
  // .inf converted to a duration is undefined behaviour; .nan fails every comparison.
  EXPECT_EQ(errorOf("pipeline:\n  stall_s: .inf\n"), "test.yaml:2: pipeline.stall_s = .inf: expected a finite number");
  EXPECT_EQ(errorOf("camera:\n  lost_after_s: .inf\n"),
            "test.yaml:2: camera.lost_after_s = .inf: expected a finite number");
  EXPECT_EQ(errorOf("robot:\n  link_timeout_s: .Inf\n"),
            "test.yaml:2: robot.link_timeout_s = .Inf: expected a finite number");
  EXPECT_EQ(errorOf("control:\n  lambda: .nan\n"), "test.yaml:2: control.lambda = .nan: expected a finite number");
  EXPECT_EQ(errorOf("control:\n  camera_offset: -.inf\n"),
            "test.yaml:2: control.camera_offset = -.inf: expected a finite number");
}

TEST(Config, TimeoutsOfABillionSecondsAreRefused) {
  EXPECT_EQ(errorOf("pipeline:\n  stall_s: 1e9\n"), "test.yaml:2: pipeline.stall_s = 1e9: must be in (0, 5]");
  EXPECT_EQ(errorOf("camera:\n  lost_after_s: 1e9\n"), "test.yaml:2: camera.lost_after_s = 1e9: must be in (0, 10]");
  EXPECT_EQ(errorOf("robot:\n  link_timeout_s: 1e9\n"), "test.yaml:2: robot.link_timeout_s = 1e9: must be in (0, 2]");
  EXPECT_EQ(errorOf("camera:\n  fps: 1e9\n"), "test.yaml:2: camera.fps = 1e9: must be in (0, 1000]");
  EXPECT_EQ(errorOf("teach:\n  record_hz: 0\n"), "test.yaml:2: teach.record_hz = 0: must be in (0, 1000]");
  // The bounds themselves are accepted.
  const DaemonConfig c =
      parseConfig("pipeline: {stall_s: 5}\ncamera: {lost_after_s: 10}\nrobot: {link_timeout_s: 2}\n", "t.yaml");
  EXPECT_DOUBLE_EQ(c.pipeline.stall_s, 5.0);
  EXPECT_DOUBLE_EQ(c.camera.lost_after_s, 10.0);
  EXPECT_DOUBLE_EQ(c.robot.link_timeout_s, 2.0);
}

TEST(Config, ACpuThisMachineLacksIsRefused) {
  const long cpus = ::sysconf(_SC_NPROCESSORS_CONF);
  ASSERT_GT(cpus, 0);
  const std::string last = std::to_string(cpus - 1);
  EXPECT_EQ(parseConfig("pipeline: {threads: {match: {cpu: " + last + "}}}\n", "t.yaml").pipeline.match.cpu, cpus - 1);
  EXPECT_EQ(errorOf("pipeline:\n  threads:\n    match: {cpu: 999}\n"),
            "test.yaml:3: pipeline.threads.match.cpu = 999: must be in [0, " + last + "] (this machine has " +
                std::to_string(cpus) + " CPUs)");
  EXPECT_EQ(errorOf("pipeline:\n  threads:\n    match: {cpu: " + std::to_string(cpus) + "}\n").substr(0, 49),
            "test.yaml:3: pipeline.threads.match.cpu = " + std::to_string(cpus) + ": must");
  EXPECT_EQ(errorOf("pipeline:\n  threads:\n    watchdog: {cpu: -1}\n").substr(0, 53),
            "test.yaml:3: pipeline.threads.watchdog.cpu = -1: must");
}

TEST(Config, ADuplicateKeyIsRefusedNotSilentlyDropped) {
  // yaml-cpp keeps the first of two equal keys; the second would be ignored.
  EXPECT_EQ(errorOf("control:\n  lambda: 1.5\n  lambda: 0.4\n"),
            "test.yaml:3: control.lambda: duplicate key (first given at line 2)");
  EXPECT_EQ(errorOf("camera: {fps: 30}\nrobot: {}\ncamera: {fps: 10}\n"),
            "test.yaml:3: camera: duplicate key (first given at line 1)");
  EXPECT_EQ(errorOf("pipeline:\n  threads:\n    match: {cpu: 0, cpu: 1}\n"),
            "test.yaml:3: pipeline.threads.match.cpu: duplicate key (first given at line 3)");
}

TEST(Config, AnUnclosedQuoteIsRefusedInsteadOfSwallowingTheNextKeys) {
  // yaml-cpp 0.7 accepts both: the value runs on to the end of the file, and
  // robot.port would silently keep its default.
  EXPECT_EQ(errorOf("camera:\n  uri: \"aravis:192.168.1.10\nrobot:\n  port: /dev/ttyUSB0\n"),
            "test.yaml:2: camera.uri: the double quote opening this value is not closed on its line");
  EXPECT_EQ(errorOf("log:\n  file: '/var/log/linenav.log\n"),
            "test.yaml:2: log.file: the single quote opening this value is not closed on its line");
  EXPECT_EQ(errorOf("pipeline:\n  threads:\n    match: {cpu: \"1}\n"),
            "test.yaml:3: pipeline.threads.match.cpu: the double quote opening this value is not closed on its line");
}

TEST(Config, ALinkTimeoutNotLongerThanTheCommandPeriodIsRefused) {
  // The daemon's driver refuses it at start (pioneer::ArcosOptions); --check must too.
  EXPECT_EQ(errorOf("robot:\n  command_period_s: 0.2\n  link_timeout_s: 0.1\n"),
            "test.yaml:3: robot.link_timeout_s: 0.1 s must be longer than robot.command_period_s (0.2 s)");
  EXPECT_EQ(errorOf("robot:\n  command_period_s: 0.5\n").substr(0, 45),
            "test.yaml:2: robot.link_timeout_s: 0.5 s must");
  EXPECT_DOUBLE_EQ(
      parseConfig("robot: {command_period_s: 0.05, link_timeout_s: 0.12}\n", "t.yaml").robot.link_timeout_s, 0.12);
}

}  // namespace
}  // namespace linenav::core
