// SPDX-License-Identifier: MIT
// Replays every file of the checked-in fuzz corpus through the decoder properties, so CI
// keeps every input the fuzzer ever needed as a regression test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "decoder_fuzz_body.hpp"

namespace {

TEST(ArcosDecoderCorpus, EveryCorpusFileKeepsTheDecoderProperties) {
  const std::filesystem::path dir = "tests/fuzz/corpus/decoder";  // tests run from the source root
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir << " missing";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(linenav::fuzz::checkArcosDecoder(bytes.data(), bytes.size()), "") << entry.path();
    ++files;
  }
  EXPECT_GE(files, 8) << "the seed corpus is smaller than what was checked in";
}

}  // namespace
