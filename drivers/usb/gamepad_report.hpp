// SPDX-License-Identifier: MIT
// Pure decoding of gamepad input reports (bytes in, typed state out; no I/O), per model:
//
// - Xbox 360 wired protocol (045e:028e, and a Logitech F710 switched to XInput, 046d:c21f):
//   20-byte message on interrupt IN endpoint 0x81. Byte 0 message type (0x00 = input
//   state; others such as LED 0x01 or rumble 0x03 status are not input), byte 1 length
//   (0x14). Byte 2: D-pad up/down/left/right, Start, Back, left/right stick click (bits
//   0..7). Byte 3: LB, RB, Guide, -, A, B, X, Y (bits 0..7). Bytes 4, 5: left/right trigger
//   0..255. Bytes 6-13: LX, LY, RX, RY as little-endian int16, +Y up.
// - Logitech F710 in DirectInput mode (046d:c219): 8-byte HID report. Byte 0 report ID
//   0x01; bytes 1-4: LX, LY, RX, RY as 0..255 (centre 0x80, 0 = left / up); byte 5: hat in
//   bits 0-3 (0 = N, clockwise to 7 = NW, 8 = released), buttons 1-4 = X, A, B, Y in bits
//   4-7; byte 6: LB, RB, LT, RT, Back, Start, left/right stick click in bits 0-7; byte 7
//   mode/status.
//
// Sticks come out in [-1, 1] with +x right and +y up whatever the model.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace linenav::usb {

struct UsbId {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
  friend bool operator==(const UsbId&, const UsbId&) = default;
};
[[nodiscard]] std::string toString(UsbId id);  // "046d:c219"

enum class GamepadModel { Xbox360Wired, F710XInput, F710DirectInput };
[[nodiscard]] const char* name(GamepadModel model);

// The model for a USB ID, or nothing when we do not know it.
[[nodiscard]] std::optional<GamepadModel> modelFor(UsbId id);
// The same, as an error message naming the vendor and product ID for unknown ones.
[[nodiscard]] GamepadModel requireModel(UsbId id);  // throws UsbError

// Buttons, one bit each, the same meaning on every model.
enum Button : std::uint32_t {
  kA = 1u << 0,
  kB = 1u << 1,
  kX = 1u << 2,
  kY = 1u << 3,
  kLB = 1u << 4,
  kRB = 1u << 5,
  kBack = 1u << 6,
  kStart = 1u << 7,
  kGuide = 1u << 8,
  kLeftStick = 1u << 9,
  kRightStick = 1u << 10,
  kDpadUp = 1u << 11,
  kDpadDown = 1u << 12,
  kDpadLeft = 1u << 13,
  kDpadRight = 1u << 14,
  kLT = 1u << 15,  // digital on DirectInput; on XInput, trigger past half travel
  kRT = 1u << 16,
};

struct GamepadState {
  double lx = 0.0, ly = 0.0;  // left stick, [-1, 1], +x right, +y up
  double rx = 0.0, ry = 0.0;  // right stick
  double lt = 0.0, rt = 0.0;  // triggers, [0, 1]
  std::uint32_t buttons = 0;
  [[nodiscard]] bool held(Button b) const noexcept { return (buttons & b) != 0; }
};

struct DecodedReport {
  enum class Kind { State, NotInput, Malformed };
  Kind kind = Kind::Malformed;
  GamepadState state;   // for State
  std::string problem;  // for Malformed: which byte and why
};

[[nodiscard]] DecodedReport decodeReport(GamepadModel model, std::span<const std::uint8_t> bytes);

}  // namespace linenav::usb
