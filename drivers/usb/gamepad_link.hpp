// SPDX-License-Identifier: MIT
// The transport under a gamepad: one opened device whose interrupt IN endpoint yields
// input reports. LibusbGamepadLink is the real one; tests use a fake that replays recorded
// reports and injects errors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "linenav/core/clock.hpp"
#include "linenav/drivers/usb/gamepad_report.hpp"

namespace linenav::usb {

struct ReadResult {
  enum class Status { Ok, Timeout, NoDevice, Error };
  Status status = Status::Timeout;
  std::size_t size = 0;  // bytes written into the buffer, for Ok
  std::string error;     // for NoDevice and Error
};

class GamepadLink {
 public:
  virtual ~GamepadLink() = default;
  GamepadLink() = default;
  GamepadLink(const GamepadLink&) = delete;
  GamepadLink& operator=(const GamepadLink&) = delete;

  [[nodiscard]] virtual UsbId id() const = 0;
  // One interrupt transfer: waits at most `timeout` for a report.
  [[nodiscard]] virtual ReadResult read(std::span<std::uint8_t> buffer, core::Duration timeout) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace linenav::usb
