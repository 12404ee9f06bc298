// SPDX-License-Identifier: MIT
// The ARCOS decoder property check shared by the libFuzzer target and the corpus replay
// test: returns an empty string when every property holds, else which one broke.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace linenav::fuzz {

[[nodiscard]] std::string checkArcosDecoder(const std::uint8_t* data, std::size_t size);

}  // namespace linenav::fuzz
