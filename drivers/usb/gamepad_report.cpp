// SPDX-License-Identifier: MIT
// Gamepad report decoding per model (layouts in gamepad_report.hpp).
#include "linenav/drivers/usb/gamepad_report.hpp"

#include <algorithm>
#include <array>
#include <cstdio>

#include "linenav/drivers/usb/usb_error.hpp"

namespace linenav::usb {

namespace {

double axis16(std::uint8_t lo, std::uint8_t hi) {
  const auto v = static_cast<std::int16_t>(static_cast<std::uint16_t>(lo | (hi << 8)));
  return std::max(-1.0, static_cast<double>(v) / 32767.0);
}

// 0..255 with 0x80 centre -> [-1, 1].
double axis8(std::uint8_t v) {
  return std::clamp((static_cast<double>(v) - 128.0) / 127.0, -1.0, 1.0);
}

std::string hexByte(std::uint8_t b) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%02x", b);
  return s;
}

// The buttons a report byte's bits stand for, bit 0 first; 0 = a bit that means nothing.
using ByteLayout = std::array<std::uint32_t, 8>;

std::uint32_t buttonsOf(std::uint8_t byte, const ByteLayout& layout) noexcept {
  std::uint32_t out = 0;
  for (std::size_t bit = 0; bit < layout.size(); ++bit) {
    if ((byte >> bit) & 1u) out |= layout[bit];
  }
  return out;
}

// Xbox 360 input report bytes 2 and 3.
constexpr ByteLayout kXboxByte2 = {kDpadUp, kDpadDown, kDpadLeft, kDpadRight, kStart, kBack, kLeftStick, kRightStick};
constexpr ByteLayout kXboxByte3 = {kLB, kRB, kGuide, 0, kA, kB, kX, kY};
// DirectInput report byte 5 (above the hat's four bits) and byte 6.
constexpr ByteLayout kDirectByte5 = {0, 0, 0, 0, kX, kA, kB, kY};
constexpr ByteLayout kDirectByte6 = {kLB, kRB, kLT, kRT, kBack, kStart, kLeftStick, kRightStick};

DecodedReport malformed(std::string why) {
  DecodedReport r;
  r.kind = DecodedReport::Kind::Malformed;
  r.problem = std::move(why);
  return r;
}

DecodedReport decodeXbox360(std::span<const std::uint8_t> b) {
  if (b.size() < 2)
    return malformed("report of " + std::to_string(b.size()) + " bytes: too short for a message header");
  if (b[0] != 0x00) {
    DecodedReport r;
    r.kind = DecodedReport::Kind::NotInput;  // LED, rumble, headset status messages
    return r;
  }
  if (b[1] != 0x14) return malformed("byte 1 (length) = " + hexByte(b[1]) + ": expected 0x14 for an input report");
  if (b.size() < 14) return malformed("input report of " + std::to_string(b.size()) + " bytes: expected 20");
  DecodedReport r;
  r.kind = DecodedReport::Kind::State;
  GamepadState& s = r.state;
  s.buttons |= buttonsOf(b[2], kXboxByte2) | buttonsOf(b[3], kXboxByte3);
  s.lt = b[4] / 255.0;
  s.rt = b[5] / 255.0;
  if (b[4] >= 128) s.buttons |= kLT;
  if (b[5] >= 128) s.buttons |= kRT;
  s.lx = axis16(b[6], b[7]);
  s.ly = axis16(b[8], b[9]);
  s.rx = axis16(b[10], b[11]);
  s.ry = axis16(b[12], b[13]);
  return r;
}

DecodedReport decodeDirectInput(std::span<const std::uint8_t> b) {
  if (b.size() < 8) return malformed("report of " + std::to_string(b.size()) + " bytes: expected 8");
  if (b[0] != 0x01) return malformed("byte 0 (report ID) = " + hexByte(b[0]) + ": expected 0x01");
  const std::uint8_t hat = b[5] & 0x0f;
  if (hat > 8) return malformed("byte 5 (hat) = " + hexByte(b[5]) + ": direction " + std::to_string(hat) + " > 8");
  DecodedReport r;
  r.kind = DecodedReport::Kind::State;
  GamepadState& s = r.state;
  s.lx = axis8(b[1]);
  s.ly = -axis8(b[2]);  // 0 is up
  s.rx = axis8(b[3]);
  s.ry = -axis8(b[4]);
  // Hat: 0 N, 1 NE, 2 E, 3 SE, 4 S, 5 SW, 6 W, 7 NW, 8 released.
  if (hat == 7 || hat == 0 || hat == 1) s.buttons |= kDpadUp;
  if (hat >= 1 && hat <= 3) s.buttons |= kDpadRight;
  if (hat >= 3 && hat <= 5) s.buttons |= kDpadDown;
  if (hat >= 5 && hat <= 7) s.buttons |= kDpadLeft;
  s.buttons |= buttonsOf(b[5], kDirectByte5) | buttonsOf(b[6], kDirectByte6);
  s.lt = (b[6] & 0x04) ? 1.0 : 0.0;
  s.rt = (b[6] & 0x08) ? 1.0 : 0.0;
  return r;
}

}  // namespace

std::string toString(UsbId id) {
  char s[16];
  std::snprintf(s, sizeof s, "%04x:%04x", id.vendor, id.product);
  return s;
}

const char* name(GamepadModel model) {
  switch (model) {
    case GamepadModel::Xbox360Wired:
      return "Xbox 360 wired controller";
    case GamepadModel::F710XInput:
      return "Logitech F710 (XInput)";
    case GamepadModel::F710DirectInput:
      return "Logitech F710 (DirectInput)";
  }
  return "?";
}

std::optional<GamepadModel> modelFor(UsbId id) {
  if (id == UsbId{0x045e, 0x028e}) return GamepadModel::Xbox360Wired;
  if (id == UsbId{0x046d, 0xc21f}) return GamepadModel::F710XInput;
  if (id == UsbId{0x046d, 0xc219}) return GamepadModel::F710DirectInput;
  return std::nullopt;
}

GamepadModel requireModel(UsbId id) {
  if (auto m = modelFor(id)) return *m;
  throw UsbError("gamepad " + toString(id) + " (vendor 0x" + toString(id).substr(0, 4) + ", product 0x" +
                 toString(id).substr(5) +
                 "): unknown model; supported: 045e:028e Xbox 360 wired, 046d:c21f Logitech F710 (XInput), "
                 "046d:c219 Logitech F710 (DirectInput)");
}

DecodedReport decodeReport(GamepadModel model, std::span<const std::uint8_t> bytes) {
  switch (model) {
    case GamepadModel::Xbox360Wired:
    case GamepadModel::F710XInput:
      return decodeXbox360(bytes);
    case GamepadModel::F710DirectInput:
      return decodeDirectInput(bytes);
  }
  return malformed("unknown model");
}

}  // namespace linenav::usb
