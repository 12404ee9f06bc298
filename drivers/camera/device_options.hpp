// SPDX-License-Identifier: MIT
// Driver options carried in a camera address after '?', e.g.
//   aravis:192.168.1.10?exposure_us=8000&gain_db=0&packet_size=8192
//   v4l2:/dev/video0?fourcc=MJPG&exposure=auto
// so the daemon's single `camera.uri` string can tune a device without new config keys.
// Unknown keys and malformed values are CameraErrors naming the address, the key and what
// was expected.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>

namespace linenav::camera {

class DeviceOptions {
 public:
  // `uri` is the whole address (for messages); `target` is the part after "scheme:".
  DeviceOptions(std::string uri, const std::string& target);

  [[nodiscard]] const std::string& target() const noexcept { return target_; }
  [[nodiscard]] const std::string& uri() const noexcept { return uri_; }

  [[nodiscard]] std::optional<std::string> string(const std::string& key);
  [[nodiscard]] std::optional<long long> integer(const std::string& key, long long lo, long long hi);
  [[nodiscard]] std::optional<double> number(const std::string& key, double lo, double hi);
  [[nodiscard]] std::optional<bool> boolean(const std::string& key);

  // Throws for any key that no accessor asked for.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& value, const std::string& what) const;

 private:
  std::string uri_;
  std::string target_;
  std::map<std::string, std::string> values_;
  std::set<std::string> used_;
};

}  // namespace linenav::camera
