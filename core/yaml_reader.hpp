// SPDX-License-Identifier: MIT
// Strict YAML reading shared by every file linenav loads (daemon config, world files, map
// metadata): each value is read into a typed field that already holds its default, and
// every problem is a ConfigError whose message names the file, the line, the key path,
// the value and what was expected, e.g.
//   conf/linenavd.yaml:14: control.lambda = -0.4: must be > 0
// A section reader remembers which keys were read; finish() turns any other key into an
// "unknown key" error, so a typo never silently falls back to a default. Numbers must be
// finite; a key given twice and a quote left open are refused (yaml_scan.hpp).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace linenav::core {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A check returns an empty string when the value is fine, else what was expected.
template <typename T>
using Check = std::function<std::string(const T&)>;

// A number as a message shows it: the shortest text that reads back (0.1, not
// 0.10000000000000001).
template <typename T>
std::string numberText(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    char buf[32];
    for (int digits = 6; digits <= 17; ++digits) {
      std::snprintf(buf, sizeof buf, "%.*g", digits, static_cast<double>(v));
      if (std::strtod(buf, nullptr) == static_cast<double>(v)) break;
    }
    return buf;
  } else {
    return std::to_string(v);
  }
}

template <typename T>
Check<T> greaterThan(T bound) {
  return [bound](const T& v) { return v > bound ? std::string() : "must be > " + numberText(bound); };
}
template <typename T>
Check<T> atLeast(T bound) {
  return [bound](const T& v) { return v >= bound ? std::string() : "must be >= " + numberText(bound); };
}
template <typename T>
Check<T> inRange(T lo, T hi) {
  return [lo, hi](const T& v) {
    return (v >= lo && v <= hi) ? std::string() : "must be in [" + numberText(lo) + ", " + numberText(hi) + "]";
  };
}
// (lo, hi]: for rates and timeouts, which must be positive and have a sane ceiling.
template <typename T>
Check<T> aboveAndAtMost(T lo, T hi) {
  return [lo, hi](const T& v) {
    return (v > lo && v <= hi) ? std::string() : "must be in (" + numberText(lo) + ", " + numberText(hi) + "]";
  };
}
Check<std::string> oneOf(std::vector<std::string> choices);
Check<std::string> nonEmpty();

class YamlReader {
 public:
  // Reads a whole file; a missing file or a YAML syntax error is a ConfigError.
  static YamlReader fromFile(const std::string& path);
  static YamlReader fromString(const std::string& text, const std::string& name);

  YamlReader(const YAML::Node& node, std::string file, std::string path);

  // Optional key: leaves `out` (the default) alone when absent.
  template <typename T>
  void get(const std::string& key, T& out, const Check<T>& check = {}) {
    read(key, out, check, false);
  }
  // Required key.
  template <typename T>
  void require(const std::string& key, T& out, const Check<T>& check = {}) {
    read(key, out, check, true);
  }
  // Optional value that may also be written as null.
  template <typename T>
  void getOptional(const std::string& key, std::optional<T>& out, const Check<T>& check = {}) {
    used_.insert(key);
    const YAML::Node child = node_[key];
    if (!child || child.IsNull()) return;
    T value{};
    convert(child, key, value);
    validate(child, key, value, check);
    out = value;
  }

  // A nested mapping; absent means an empty mapping (all defaults).
  [[nodiscard]] YamlReader section(const std::string& key);
  // A required sequence; each element gets its own reader named key[i].
  [[nodiscard]] std::vector<YamlReader> sequence(const std::string& key, bool required = true);
  [[nodiscard]] bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }

  // Errors for keys that no get/require/section asked for.
  void finish() const;

  // An error at this node (or at one of its keys) in the standard format.
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] std::string keyPath(const std::string& key) const;
  [[nodiscard]] const YAML::Node& node() const { return node_; }

 private:
  template <typename T>
  void read(const std::string& key, T& out, const Check<T>& check, bool required) {
    used_.insert(key);
    const YAML::Node child = node_[key];
    if (!child) {
      if (required) fail(key, "missing required key");
      return;
    }
    T value{};
    convert(child, key, value);
    validate(child, key, value, check);
    out = std::move(value);
  }

  template <typename T>
  void convert(const YAML::Node& child, const std::string& key, T& value) const {
    if (!child.IsScalar()) {
      failAt(child, key, describe(child), expectedName<T>());
    }
    try {
      if constexpr (std::is_same_v<T, bool>) {
        value = child.as<bool>();
      } else if constexpr (std::is_integral_v<T>) {
        // Parse through long long so "1.5" and "abc" both fail as not-an-integer.
        const long long wide = child.as<long long>();
        const bool fits = std::is_signed_v<T>
                              ? wide >= static_cast<long long>(std::numeric_limits<T>::lowest()) &&
                                    wide <= static_cast<long long>(std::numeric_limits<T>::max())
                              : wide >= 0 && static_cast<unsigned long long>(wide) <=
                                                 static_cast<unsigned long long>(std::numeric_limits<T>::max());
        if (!fits) failAt(child, key, child.Scalar(), "integer out of range for the field");
        value = static_cast<T>(wide);
      } else {
        value = child.as<T>();
      }
    } catch (const YAML::BadConversion&) {
      failAt(child, key, child.Scalar(), expectedName<T>());
    }
    if constexpr (std::is_floating_point_v<T>) {
      // yaml-cpp reads .inf and .nan; no field of ours means either (a timeout of .inf
      // would even make the conversion to a duration undefined).
      if (!std::isfinite(value)) failAt(child, key, child.Scalar(), "expected a finite number");
    }
  }

  template <typename T>
  void validate(const YAML::Node& child, const std::string& key, const T& value, const Check<T>& check) const {
    if (!check) return;
    const std::string problem = check(value);
    if (!problem.empty()) failAt(child, key, child.Scalar(), problem);
  }

  template <typename T>
  static std::string expectedName() {
    if constexpr (std::is_same_v<T, bool>) return "expected true or false";
    else if constexpr (std::is_integral_v<T>) return "expected an integer";
    else if constexpr (std::is_floating_point_v<T>) return "expected a number";
    else return "expected a string";
  }

  static std::string describe(const YAML::Node& node);
  [[noreturn]] void failAt(const YAML::Node& at, const std::string& key, const std::string& value,
                           const std::string& what) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::set<std::string> used_;
};

}  // namespace linenav::core
