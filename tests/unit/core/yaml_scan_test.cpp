// SPDX-License-Identifier: MIT
// The lexer that finds quotes left open and the walk that finds keys given twice: what
// they refuse, what legal YAML they leave alone, and that every YAML file the project
// ships passes both.
#include "linenav/core/yaml_scan.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "linenav/core/yaml_reader.hpp"

namespace linenav::core {
namespace {

std::string openQuote(const std::string& text) {
  const auto p = findOpenQuote(text);
  return p ? std::to_string(p->line) + " " + p->key_path : "none";
}

TEST(YamlScan, QuoteLeftOpenIsFoundWithItsLineAndKeyPath) {
  EXPECT_EQ(openQuote("a:\n  b: \"x\n  c: 1\n"), "2 a.b");
  EXPECT_EQ(openQuote("a:\n  b: 'x\n"), "2 a.b");
  EXPECT_EQ(openQuote("a: \"x"), "1 a");  // at the very end, no newline
  EXPECT_EQ(openQuote("list:\n  - name: \"door\n"), "2 list.name");
  EXPECT_EQ(openQuote("t:\n  acquire: {cpu: 0, priority: \"60}\n"), "2 t.acquire.priority");
  EXPECT_EQ(openQuote("- \"x\n"), "1 ");
  EXPECT_EQ(openQuote("\"key: 1\n"), "1 ");
}

TEST(YamlScan, LegalQuotingIsLeftAlone) {
  EXPECT_EQ(openQuote("a: \"x\"  # a \"comment\n"), "none");
  EXPECT_EQ(openQuote("a: 'it''s'\nb: \"say \\\"hi\\\"\"\n"), "none");
  EXPECT_EQ(openQuote("a: abc\"def\nb: it's\n"), "none");  // quotes inside plain scalars
  EXPECT_EQ(openQuote("# don't\na: 1 # it's fine\n"), "none");
  EXPECT_EQ(openQuote("a: |\n  it's \"raw\n  text\nb: 'ok'\n"), "none");  // block scalar content
  EXPECT_EQ(openQuote("a: >-\n  folded 'text\nb: 1\n"), "none");
  EXPECT_EQ(openQuote("a: [\"x\", 'y',\n    \"z\"]\nb: {k: \"v\", \"q\": 'w'}\n"), "none");
  EXPECT_EQ(openQuote("a: sim:corridor\nb: \"\"\nc: ''\n"), "none");
  EXPECT_EQ(openQuote("a: !tag \"x\"\nb: &anchor 'y'\n"), "none");
  EXPECT_EQ(openQuote("a: 1\r\nb: \"x\"\r\n"), "none");
}

TEST(YamlScan, DuplicateKeyIsFoundAtAnyDepth) {
  const auto top = findDuplicateKey(YAML::Load("a: 1\nb: 2\na: 3\n"));
  ASSERT_TRUE(top.has_value());
  EXPECT_EQ(top->line, 3);
  EXPECT_EQ(top->key_path, "a");
  const auto deep = findDuplicateKey(YAML::Load("l:\n  - {x: 1}\n  - {x: 1, y: 2, y: 3}\n"));
  ASSERT_TRUE(deep.has_value());
  EXPECT_EQ(deep->key_path, "l[1].y");
  EXPECT_EQ(deep->what, "duplicate key (first given at line 3)");
  EXPECT_FALSE(findDuplicateKey(YAML::Load("a: {x: 1}\nb: {x: 1}\nc: [1, 1]\n")).has_value());
}

TEST(YamlScan, EveryYamlFileTheProjectShipsPasses) {
  // Tests run from the source root (see linenav_add_gtest).
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator("conf")) {
    if (entry.path().extension() != ".yaml") continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    ++files;
    const auto open = findOpenQuote(text.str());
    EXPECT_FALSE(open.has_value()) << entry.path() << ":" << (open ? open->line : 0);
    EXPECT_NO_THROW((void)YamlReader::fromString(text.str(), entry.path().string())) << entry.path();
  }
  EXPECT_GE(files, 3);
}

}  // namespace
}  // namespace linenav::core
