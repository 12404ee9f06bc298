// SPDX-License-Identifier: MIT
// libFuzzer entry point for the ARCOS decoder (make fuzz).
#include <cstdio>
#include <cstdlib>

#include "decoder_fuzz_body.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string broken = linenav::fuzz::checkArcosDecoder(data, size);
  if (!broken.empty()) {
    std::fprintf(stderr, "ARCOS decoder property violated: %s\n", broken.c_str());
    std::abort();
  }
  return 0;
}
