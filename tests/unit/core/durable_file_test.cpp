// SPDX-License-Identifier: MIT
// Durable writes: a replaced file holds exactly the new text and no temporary is left
// behind; when any step fails the old file is still whole and the error, of the caller's
// type, names the path at fault.
#include "linenav/core/durable_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace linenav::core {
namespace {

namespace fs = std::filesystem;

class TestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class DurableFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("linenav-durable-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  fs::path dir_;
};

TEST_F(DurableFileTest, ReplaceWritesTheTextAndLeavesNoTemporary) {
  const fs::path file = dir_ / "estop.json";
  replaceFileDurably<TestError>(file, "first\n");
  EXPECT_EQ(read(file), "first\n");
  replaceFileDurably<TestError>(file, std::string(100000, 'x'));
  EXPECT_EQ(read(file), std::string(100000, 'x'));
  replaceFileDurably<TestError>(file, "");
  EXPECT_EQ(fs::file_size(file), 0u);
  EXPECT_FALSE(fs::exists(dir_ / "estop.json.tmp"));
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST_F(DurableFileTest, AFailedWriteKeepsTheOldFileAndNamesTheTemporary) {
  const fs::path file = dir_ / "map.yaml";
  replaceFileDurably<TestError>(file, "old\n");
  // The temporary cannot be created: a directory stands where it would go.
  fs::create_directory(dir_ / "map.yaml.tmp");
  try {
    replaceFileDurably<TestError>(file, "new\n");
    FAIL() << "expected TestError";
  } catch (const TestError& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "map.yaml.tmp").string() + ": write failed");
  }
  EXPECT_EQ(read(file), "old\n");
}

TEST_F(DurableFileTest, AFailedRenameKeepsWhatWasThereAndNamesTheFile) {
  // A non-empty directory where the file should go: rename(2) cannot replace it.
  const fs::path file = dir_ / "taken";
  fs::create_directories(file / "inside");
  try {
    replaceFileDurably<TestError>(file, "text");
    FAIL() << "expected TestError";
  } catch (const TestError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file.string() + ": cannot rename into place: ", 0), 0u) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(file / "inside"));
}

TEST_F(DurableFileTest, AMissingDirectoryIsAnErrorOfTheCallersType) {
  const fs::path file = dir_ / "no-such-dir" / "file";
  EXPECT_THROW(replaceFileDurably<TestError>(file, "x"), TestError);
  EXPECT_FALSE(fs::exists(file));
}

TEST_F(DurableFileTest, SyncPathSaysWhyItFailed) {
  std::ofstream(dir_ / "f") << "x";
  EXPECT_EQ(syncPath(dir_ / "f"), "");
  EXPECT_EQ(syncPath(dir_, true), "");
  EXPECT_EQ(syncPath(dir_ / "absent").rfind("cannot open to fsync: ", 0), 0u);
  // A regular file is not a directory.
  EXPECT_EQ(syncPath(dir_ / "f", true).rfind("cannot open to fsync: ", 0), 0u);
  EXPECT_THROW(syncPathOrThrow<TestError>(dir_ / "absent"), TestError);
}

}  // namespace
}  // namespace linenav::core
