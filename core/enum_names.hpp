// SPDX-License-Identifier: MIT
// The names of an enum's values as one table: the name of a value and the value of a name,
// for enums whose values run 0..N-1 in declaration order. Header-only and constexpr, so a
// library that links nothing of ours (the control client) prints and parses exactly the
// names the daemon writes.
//
// Invariant: the table holds one distinct name per value, in the enum's order; the enum's
// header static_asserts the count against its last value.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace linenav::core {

template <class E, std::size_t N>
class EnumNames {
 public:
  explicit constexpr EnumNames(std::array<const char*, N> names) noexcept : names_(names) {}

  // "unknown" for a value outside the table (a cast from a wider integer).
  [[nodiscard]] constexpr const char* name(E e) const noexcept {
    const auto i = static_cast<std::size_t>(e);
    return i < N ? names_[i] : "unknown";
  }
  // Nothing when no value has that name.
  [[nodiscard]] constexpr std::optional<E> parse(std::string_view name) const noexcept {
    for (std::size_t i = 0; i < N; ++i) {
      if (name == names_[i]) return static_cast<E>(i);
    }
    return std::nullopt;
  }
  [[nodiscard]] static constexpr std::size_t size() noexcept { return N; }

 private:
  std::array<const char*, N> names_;
};

}  // namespace linenav::core
