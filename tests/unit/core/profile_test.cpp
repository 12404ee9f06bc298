// SPDX-License-Identifier: MIT
// `profile: paper` (core/profile.hpp): every departure set back to the paper's value, keys
// written in the sections winning over the profile, clear errors, and the README's list of
// departures in step with the table.
#include "linenav/core/profile.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "linenav/tests/support/config_error.hpp"

namespace linenav::core {
namespace {

using test::errorOf;

TEST(Profile, AbsentOrDefaultProfileGivesTheBuiltInDefaults) {
  const DaemonConfig none = parseConfig("", "empty.yaml");
  const DaemonConfig named = parseConfig("profile: default\n", "default.yaml");
  EXPECT_EQ(none.profile, "default");
  EXPECT_EQ(named.profile, "default");
  EXPECT_DOUBLE_EQ(named.control.lateral_gain, DaemonConfig{}.control.lateral_gain);
  EXPECT_EQ(named.navigation.min_three_view_matches, DaemonConfig{}.navigation.min_three_view_matches);
}

TEST(Profile, PaperProfileSetsEveryDepartureToThePapersValue) {
  const DaemonConfig c = parseConfig("profile: paper\n", "paper.yaml");
  EXPECT_EQ(c.profile, "paper");
  // Sec. II-C.
  EXPECT_EQ(c.navigation.min_three_view_matches, 20);
  EXPECT_DOUBLE_EQ(c.navigation.min_inlier_ratio, 0.5);
  EXPECT_DOUBLE_EQ(c.navigation.min_three_view_fraction, 0.0);
  EXPECT_DOUBLE_EQ(c.navigation.min_motion_px, 0.0);
  EXPECT_FALSE(c.navigation.rematch_key_lines);
  // Sec. II-B.
  EXPECT_DOUBLE_EQ(c.features.describe_smoothing_px, 0.0);
  EXPECT_FALSE(c.matching.three_view_nearest);
  // Sec. II-D.
  EXPECT_FALSE(c.navigation.segment_check);
  EXPECT_EQ(c.navigation.initial_agreement, 1);
  EXPECT_DOUBLE_EQ(c.navigation.bridge_rad, 0.0);
  EXPECT_DOUBLE_EQ(c.navigation.degenerate_hold_s, 0.0);
  EXPECT_DOUBLE_EQ(c.navigation.degenerate_decay_s, 0.0);
  EXPECT_FALSE(c.navigation.end_approach);
  EXPECT_DOUBLE_EQ(c.navigation.end_slow_m, 0.0);
  EXPECT_EQ(c.navigation.switch_trial_frames, 0);
  EXPECT_DOUBLE_EQ(c.navigation.ambiguity_ratio, 0.0);
  // Sec. II-E.
  EXPECT_DOUBLE_EQ(c.control.h1, 0.6);
  EXPECT_DOUBLE_EQ(c.control.h2, 0.4);
  EXPECT_DOUBLE_EQ(c.control.lateral_gain, 0.0);
  EXPECT_DOUBLE_EQ(c.control.outlier_k, 0.0);
  EXPECT_EQ(c.control.min_three_view_lines, 3);
  EXPECT_DOUBLE_EQ(c.control.two_view_h2, 0.0);
  EXPECT_DOUBLE_EQ(c.control.j_a_min, 0.0);
  EXPECT_DOUBLE_EQ(c.control.turn_exit_fraction, 1.0);
  EXPECT_DOUBLE_EQ(c.control.turn_hold_s, 0.0);
  EXPECT_DOUBLE_EQ(c.control.v_straight, 0.15);
  EXPECT_DOUBLE_EQ(c.control.v_turn, 0.075);
  // Not a departure: left alone.
  EXPECT_EQ(c.camera.uri, DaemonConfig{}.camera.uri);
  EXPECT_DOUBLE_EQ(c.pipeline.deadline_s, DaemonConfig{}.pipeline.deadline_s);
}

// Each table entry is a key the config reads (not an unknown one) and its value passes the
// config's own checks.
TEST(Profile, EveryDepartureIsAConfigKeyAndItsValueIsValid) {
  for (const Departure& d : paperDepartures()) {
    const std::string key(d.key);
    const std::size_t dot = key.find('.');
    ASSERT_NE(dot, std::string::npos) << key;
    const std::string section = key.substr(0, dot);
    const std::string name = key.substr(dot + 1);
    std::string yaml = section + ":\n  " + name + ": " + std::string(d.paper) + "\n";
    // h1 and h2 are checked together (h1 + h2 = 1).
    if (key == "control.h1") yaml += "  h2: 0.4\n";
    if (key == "control.h2") yaml += "  h1: 0.6\n";
    EXPECT_EQ(errorOf(yaml), "no error") << key;
    const std::string wrong = errorOf(section + ":\n  " + name + ": [1, 2]\n");
    EXPECT_EQ(wrong.find("unknown key"), std::string::npos) << key << ": " << wrong;
    EXPECT_NE(wrong.find(key), std::string::npos) << key << ": " << wrong;
  }
}

TEST(Profile, KeysWrittenInTheSectionsWinOverTheProfile) {
  const DaemonConfig c = parseConfig(
      "profile: paper\n"
      "control:\n  lateral_gain: 4.0\n"
      "navigation:\n  min_three_view_matches: 25\n",
      "mixed.yaml");
  EXPECT_DOUBLE_EQ(c.control.lateral_gain, 4.0);
  EXPECT_EQ(c.navigation.min_three_view_matches, 25);
  EXPECT_DOUBLE_EQ(c.control.outlier_k, 0.0);  // the rest stays the paper's
  EXPECT_DOUBLE_EQ(c.features.describe_smoothing_px, 0.0);
  // The position of the key does not matter either.
  const DaemonConfig after = parseConfig("control:\n  lateral_gain: 4.0\nprofile: paper\n", "after.yaml");
  EXPECT_DOUBLE_EQ(after.control.lateral_gain, 4.0);
  EXPECT_DOUBLE_EQ(after.control.outlier_k, 0.0);
}

TEST(Profile, UnknownProfileNamesTheKeyAndTheChoices) {
  EXPECT_EQ(errorOf("profile: papr\n"), "test.yaml:1: profile = papr: must be one of: default, paper");
  EXPECT_NE(errorOf("profile: [paper]\n").find("profile"), std::string::npos);
}

// A key written in a section wins over the profile, so the shipped config must leave the
// departures unwritten (commented out with their default), or `profile: paper` in it would
// change nothing for them.
TEST(Profile, ShippedConfigLeavesEveryDepartureToTheProfile) {
  const YAML::Node shipped = YAML::LoadFile("conf/linenavd.yaml");  // tests run from the source root
  for (const Departure& d : paperDepartures()) {
    const std::string key(d.key);
    const std::size_t dot = key.find('.');
    const YAML::Node section = shipped[key.substr(0, dot)];
    EXPECT_FALSE(section && section.IsMap() && section[key.substr(dot + 1)])
        << "conf/linenavd.yaml sets " << key << ", which would override profile: paper";
  }
  std::ifstream in("conf/linenavd.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::size_t at = yaml.find("profile: default");
  ASSERT_NE(at, std::string::npos);
  yaml.replace(at, 16, "profile: paper");
  const DaemonConfig c = parseConfig(yaml, "conf/linenavd.yaml (profile: paper)");
  EXPECT_EQ(c.profile, "paper");
  EXPECT_DOUBLE_EQ(c.control.lateral_gain, 0.0);
  EXPECT_EQ(c.navigation.min_three_view_matches, 20);
}

// README.md "Where linenav departs from the paper" names each key with the paper's value as
// `key` ... [value], so the table and the documentation cannot drift apart.
TEST(Profile, ReadmeListsEveryDepartureWithThePapersValue) {
  std::ifstream in("README.md");
  ASSERT_TRUE(in);
  std::stringstream text;
  text << in.rdbuf();
  const std::string readme = text.str();
  const std::size_t start = readme.find("## Where linenav departs from the paper");
  ASSERT_NE(start, std::string::npos) << "README.md has no departures section";
  const std::size_t end = readme.find("\n## ", start + 1);
  const std::string section = readme.substr(start, end == std::string::npos ? std::string::npos : end - start);
  for (const Departure& d : paperDepartures()) {
    const std::string entry = "`" + std::string(d.key) + "`";
    const std::size_t at = section.find(entry);
    ASSERT_NE(at, std::string::npos) << "README does not list " << d.key;
    const std::size_t line_end = section.find('\n', at);
    const std::string line = section.substr(at, line_end - at);
    EXPECT_NE(line.find("[" + std::string(d.paper) + "]"), std::string::npos)
        << "README line of " << d.key << " does not give the paper's value [" << d.paper << "]: " << line;
  }
}

}  // namespace
}  // namespace linenav::core
