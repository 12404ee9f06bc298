// SPDX-License-Identifier: MIT
// Parsing of "target?key=value&..." camera address options.
#include "linenav/drivers/camera/device_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "linenav/drivers/camera/camera.hpp"

namespace linenav::camera {

DeviceOptions::DeviceOptions(std::string uri, const std::string& target) : uri_(std::move(uri)) {
  const auto q = target.find('?');
  target_ = target.substr(0, q);
  if (q == std::string::npos) return;
  std::string rest = target.substr(q + 1);
  std::size_t start = 0;
  while (start <= rest.size()) {
    const auto amp = rest.find('&', start);
    const std::string item = rest.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
    if (!item.empty()) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw CameraError("camera address '" + uri_ + "': option '" + item + "': expected key=value");
      }
      const std::string key = item.substr(0, eq);
      if (values_.count(key) != 0) {
        throw CameraError("camera address '" + uri_ + "': option '" + key + "' given twice");
      }
      values_[key] = item.substr(eq + 1);
    }
    if (amp == std::string::npos) break;
    start = amp + 1;
  }
}

void DeviceOptions::fail(const std::string& key, const std::string& value, const std::string& what) const {
  throw CameraError("camera address '" + uri_ + "': " + key + " = " + value + ": " + what);
}

std::optional<std::string> DeviceOptions::string(const std::string& key) {
  used_.insert(key);
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::optional<long long> DeviceOptions::integer(const std::string& key, long long lo, long long hi) {
  const auto s = string(key);
  if (!s) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s->c_str(), &end, 10);
  if (s->empty() || end != s->c_str() + s->size() || errno != 0) fail(key, *s, "expected an integer");
  if (v < lo || v > hi) fail(key, *s, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

std::optional<double> DeviceOptions::number(const std::string& key, double lo, double hi) {
  const auto s = string(key);
  if (!s) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s->c_str(), &end);
  if (s->empty() || end != s->c_str() + s->size() || errno != 0 || !std::isfinite(v)) {
    fail(key, *s, "expected a number");
  }
  if (v < lo || v > hi) fail(key, *s, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

std::optional<bool> DeviceOptions::boolean(const std::string& key) {
  const auto s = string(key);
  if (!s) return std::nullopt;
  if (*s == "1" || *s == "true" || *s == "on" || *s == "yes") return true;
  if (*s == "0" || *s == "false" || *s == "off" || *s == "no") return false;
  fail(key, *s, "expected true or false");
}

void DeviceOptions::finish() const {
  for (const auto& [key, value] : values_) {
    if (used_.count(key) == 0) fail(key, value, "unknown option");
  }
}

}  // namespace linenav::camera
