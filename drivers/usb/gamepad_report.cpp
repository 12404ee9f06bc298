// Gamepad report decoding per model (layouts in gamepad_report.hpp).
#include "linenav/drivers/usb/gamepad_report.hpp"

#include <algorithm>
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
  const std::uint8_t b2 = b[2], b3 = b[3];
  if (b2 & 0x01) s.buttons |= kDpadUp;
  if (b2 & 0x02) s.buttons |= kDpadDown;
  if (b2 & 0x04) s.buttons |= kDpadLeft;
  if (b2 & 0x08) s.buttons |= kDpadRight;
  if (b2 & 0x10) s.buttons |= kStart;
  if (b2 & 0x20) s.buttons |= kBack;
  if (b2 & 0x40) s.buttons |= kLeftStick;
  if (b2 & 0x80) s.buttons |= kRightStick;
  if (b3 & 0x01) s.buttons |= kLB;
  if (b3 & 0x02) s.buttons |= kRB;
  if (b3 & 0x04) s.buttons |= kGuide;
  if (b3 & 0x10) s.buttons |= kA;
  if (b3 & 0x20) s.buttons |= kB;
  if (b3 & 0x40) s.buttons |= kX;
  if (b3 & 0x80) s.buttons |= kY;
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
  const std::uint8_t b5 = b[5], b6 = b[6];
  if (b5 & 0x10) s.buttons |= kX;
  if (b5 & 0x20) s.buttons |= kA;
  if (b5 & 0x40) s.buttons |= kB;
  if (b5 & 0x80) s.buttons |= kY;
  if (b6 & 0x01) s.buttons |= kLB;
  if (b6 & 0x02) s.buttons |= kRB;
  if (b6 & 0x04) s.buttons |= kLT;
  if (b6 & 0x08) s.buttons |= kRT;
  if (b6 & 0x10) s.buttons |= kBack;
  if (b6 & 0x20) s.buttons |= kStart;
  if (b6 & 0x40) s.buttons |= kLeftStick;
  if (b6 & 0x80) s.buttons |= kRightStick;
  s.lt = (b6 & 0x04) ? 1.0 : 0.0;
  s.rt = (b6 & 0x08) ? 1.0 : 0.0;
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
