// SPDX-License-Identifier: MIT
// Report decoding on byte sequences as the pads send them.
#include "linenav/drivers/usb/gamepad_report.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "linenav/drivers/usb/usb_error.hpp"

namespace linenav::usb {
namespace {

using Bytes = std::vector<std::uint8_t>;

GamepadState decodeState(GamepadModel m, const Bytes& b) {
  const DecodedReport d = decodeReport(m, b);
  EXPECT_EQ(d.kind, DecodedReport::Kind::State) << d.problem;
  return d.state;
}

// Xbox 360 wired: 20 bytes, type 0x00, length 0x14.
Bytes xbox(std::uint8_t b2, std::uint8_t b3, std::uint8_t lt, std::uint8_t rt, std::int16_t lx, std::int16_t ly,
           std::int16_t rx, std::int16_t ry) {
  Bytes b(20, 0);
  b[1] = 0x14;
  b[2] = b2;
  b[3] = b3;
  b[4] = lt;
  b[5] = rt;
  const auto put = [&b](int at, std::int16_t v) {
    b[static_cast<std::size_t>(at)] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v) & 0xff);
    b[static_cast<std::size_t>(at) + 1] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v) >> 8);
  };
  put(6, lx);
  put(8, ly);
  put(10, rx);
  put(12, ry);
  return b;
}

TEST(Xbox360Report, RestingPadWithStickNoiseDecodes) {
  // A wired pad at rest: the sticks are never exactly centred.
  const Bytes rest = {0x00, 0x14, 0x00, 0x00, 0x00, 0x00, 0x3f, 0xf6, 0x49, 0xf6,
                      0x6d, 0x05, 0x71, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00};
  const GamepadState s = decodeState(GamepadModel::Xbox360Wired, rest);
  EXPECT_EQ(s.buttons, 0U);
  EXPECT_NEAR(s.lx, -2497.0 / 32767.0, 1e-9);
  EXPECT_NEAR(s.ly, -2487.0 / 32767.0, 1e-9);
  EXPECT_NEAR(s.rx, 1389.0 / 32767.0, 1e-9);
  EXPECT_NEAR(s.ry, 369.0 / 32767.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.lt, 0.0);
}

TEST(Xbox360Report, EveryButtonBitMapsToItsButton) {
  const std::pair<std::pair<std::uint8_t, std::uint8_t>, std::uint32_t> cases[] = {
      {{0x01, 0}, kDpadUp}, {{0x02, 0}, kDpadDown}, {{0x04, 0}, kDpadLeft},  {{0x08, 0}, kDpadRight},
      {{0x10, 0}, kStart},  {{0x20, 0}, kBack},     {{0x40, 0}, kLeftStick}, {{0x80, 0}, kRightStick},
      {{0, 0x01}, kLB},     {{0, 0x02}, kRB},       {{0, 0x04}, kGuide},     {{0, 0x10}, kA},
      {{0, 0x20}, kB},      {{0, 0x40}, kX},        {{0, 0x80}, kY}};
  for (const auto& [bytes, button] : cases) {
    const GamepadState s = decodeState(GamepadModel::Xbox360Wired, xbox(bytes.first, bytes.second, 0, 0, 0, 0, 0, 0));
    EXPECT_EQ(s.buttons, button) << "byte2 " << int(bytes.first) << " byte3 " << int(bytes.second);
  }
}

TEST(Xbox360Report, SticksAndTriggersSpanTheirRanges) {
  GamepadState s = decodeState(GamepadModel::F710XInput, xbox(0, 0, 255, 64, 32767, -32768, -32768, 32767));
  EXPECT_DOUBLE_EQ(s.lx, 1.0);
  EXPECT_DOUBLE_EQ(s.ly, -1.0);  // pushed down
  EXPECT_DOUBLE_EQ(s.rx, -1.0);
  EXPECT_DOUBLE_EQ(s.ry, 1.0);
  EXPECT_DOUBLE_EQ(s.lt, 1.0);
  EXPECT_NEAR(s.rt, 64.0 / 255.0, 1e-12);
  EXPECT_TRUE(s.held(kLT));
  EXPECT_FALSE(s.held(kRT));
}

TEST(Xbox360Report, StatusMessagesAreNotInputAndBadOnesNameTheByte) {
  const Bytes led = {0x01, 0x03, 0x06};  // LED status
  EXPECT_EQ(decodeReport(GamepadModel::Xbox360Wired, led).kind, DecodedReport::Kind::NotInput);
  const Bytes rumble = {0x03, 0x03, 0x03};
  EXPECT_EQ(decodeReport(GamepadModel::Xbox360Wired, rumble).kind, DecodedReport::Kind::NotInput);

  Bytes bad_len = xbox(0, 0, 0, 0, 0, 0, 0, 0);
  bad_len[1] = 0x13;
  DecodedReport d = decodeReport(GamepadModel::Xbox360Wired, bad_len);
  EXPECT_EQ(d.kind, DecodedReport::Kind::Malformed);
  EXPECT_NE(d.problem.find("byte 1 (length) = 0x13"), std::string::npos) << d.problem;

  const Bytes truncated = {0x00, 0x14, 0x00, 0x00, 0x00};
  d = decodeReport(GamepadModel::Xbox360Wired, truncated);
  EXPECT_EQ(d.kind, DecodedReport::Kind::Malformed);
  EXPECT_NE(d.problem.find("5 bytes"), std::string::npos) << d.problem;

  d = decodeReport(GamepadModel::Xbox360Wired, Bytes{0x00});
  EXPECT_EQ(d.kind, DecodedReport::Kind::Malformed);
}

// F710 DirectInput: 8 bytes, report ID 0x01.
TEST(F710DirectInputReport, NeutralAndFullDeflection) {
  GamepadState s = decodeState(GamepadModel::F710DirectInput, Bytes{0x01, 0x80, 0x80, 0x80, 0x80, 0x08, 0x00, 0x06});
  EXPECT_EQ(s.buttons, 0U);
  EXPECT_DOUBLE_EQ(s.lx, 0.0);
  EXPECT_DOUBLE_EQ(s.ly, 0.0);
  // Left stick full up-left, right stick full down-right.
  s = decodeState(GamepadModel::F710DirectInput, Bytes{0x01, 0x00, 0x00, 0xff, 0xff, 0x08, 0x00, 0x06});
  EXPECT_DOUBLE_EQ(s.lx, -1.0);
  EXPECT_DOUBLE_EQ(s.ly, 1.0);
  EXPECT_DOUBLE_EQ(s.rx, 1.0);
  EXPECT_DOUBLE_EQ(s.ry, -1.0);
}

TEST(F710DirectInputReport, ButtonsAndHat) {
  const std::pair<std::pair<std::uint8_t, std::uint8_t>, std::uint32_t> cases[] = {
      {{0x18, 0x00}, kX},         {{0x28, 0x00}, kA},
      {{0x48, 0x00}, kB},         {{0x88, 0x00}, kY},
      {{0x08, 0x01}, kLB},        {{0x08, 0x02}, kRB},
      {{0x08, 0x04}, kLT},        {{0x08, 0x08}, kRT},
      {{0x08, 0x10}, kBack},      {{0x08, 0x20}, kStart},
      {{0x08, 0x40}, kLeftStick}, {{0x08, 0x80}, kRightStick},
      {{0x00, 0x00}, kDpadUp},    {{0x01, 0x00}, kDpadUp | kDpadRight},
      {{0x02, 0x00}, kDpadRight}, {{0x03, 0x00}, kDpadDown | kDpadRight},
      {{0x04, 0x00}, kDpadDown},  {{0x05, 0x00}, kDpadDown | kDpadLeft},
      {{0x06, 0x00}, kDpadLeft},  {{0x07, 0x00}, kDpadUp | kDpadLeft}};
  for (const auto& [bytes, buttons] : cases) {
    const GamepadState s = decodeState(GamepadModel::F710DirectInput,
                                       Bytes{0x01, 0x80, 0x80, 0x80, 0x80, bytes.first, bytes.second, 0x06});
    EXPECT_EQ(s.buttons, buttons) << "byte5 " << int(bytes.first) << " byte6 " << int(bytes.second);
  }
}

TEST(F710DirectInputReport, MalformedReportsNameTheByte) {
  DecodedReport d = decodeReport(GamepadModel::F710DirectInput, Bytes{0x02, 0x80, 0x80, 0x80, 0x80, 0x08, 0x00, 0x06});
  EXPECT_EQ(d.kind, DecodedReport::Kind::Malformed);
  EXPECT_NE(d.problem.find("byte 0 (report ID) = 0x02"), std::string::npos) << d.problem;
  d = decodeReport(GamepadModel::F710DirectInput, Bytes{0x01, 0x80, 0x80, 0x80, 0x80, 0x09, 0x00, 0x06});
  EXPECT_NE(d.problem.find("byte 5 (hat) = 0x09"), std::string::npos) << d.problem;
  d = decodeReport(GamepadModel::F710DirectInput, Bytes{0x01, 0x80, 0x80});
  EXPECT_NE(d.problem.find("3 bytes: expected 8"), std::string::npos) << d.problem;
}

TEST(GamepadModels, KnownIdsAndAnUnknownOneNamed) {
  EXPECT_EQ(modelFor({0x045e, 0x028e}), GamepadModel::Xbox360Wired);
  EXPECT_EQ(modelFor({0x046d, 0xc21f}), GamepadModel::F710XInput);
  EXPECT_EQ(modelFor({0x046d, 0xc219}), GamepadModel::F710DirectInput);
  EXPECT_FALSE(modelFor({0x054c, 0x05c4}).has_value());
  try {
    (void)requireModel({0x054c, 0x05c4});
    FAIL() << "unknown model accepted";
  } catch (const UsbError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("054c:05c4"), std::string::npos) << m;
    EXPECT_NE(m.find("vendor 0x054c"), std::string::npos) << m;
    EXPECT_NE(m.find("product 0x05c4"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace linenav::usb
