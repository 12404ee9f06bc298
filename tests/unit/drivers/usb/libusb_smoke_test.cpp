// SPDX-License-Identifier: MIT
// libusb on this machine: the context starts, enumeration works (and finds no gamepad
// where there is no USB stack), hotplug registers or says clearly that it cannot, and
// addresses parse.
#include <gtest/gtest.h>

#include <atomic>

#include "linenav/drivers/usb/libusb_gamepad.hpp"

namespace linenav::usb {
namespace {

TEST(Libusb, ContextStartsAndEnumerates) {
  UsbContext ctx;
  const std::vector<UsbDeviceInfo> devices = ctx.devices();
  std::printf("[ usb      ] %zu USB devices, hotplug %s\n", devices.size(),
              ctx.hotplugSupported() ? "supported" : "unsupported");
  bool gamepad_present = false;
  for (const auto& d : devices) gamepad_present = gamepad_present || modelFor(d.id).has_value();
  if (gamepad_present) GTEST_SKIP() << "a supported gamepad is connected; the no-gamepad path cannot be checked";
  try {
    (void)ctx.openGamepad("usb:auto");
    FAIL() << "opened a gamepad that is not there";
  } catch (const UsbError& e) {
    EXPECT_NE(std::string(e.what()).find("no supported gamepad is connected"), std::string::npos) << e.what();
  }
  try {
    (void)ctx.openGamepad("usb:046d:c219");
    FAIL() << "opened a gamepad that is not there";
  } catch (const UsbError& e) {
    EXPECT_NE(std::string(e.what()).find("device 046d:c219 is not connected"), std::string::npos) << e.what();
  }
}

TEST(Libusb, HotplugRegistersOrSaysItIsUnsupported) {
  UsbContext ctx;
  std::atomic<int> arrivals{0};
  if (ctx.hotplugSupported()) {
    ctx.watch(UsbId{0x046d, 0xc219}, [&](UsbId, bool arrived) { arrivals += arrived ? 1 : 0; });
    EXPECT_TRUE(ctx.watching());
    EXPECT_THROW(ctx.watch(std::nullopt, [](UsbId, bool) {}), UsbError);
    std::size_t present = 0;
    for (const auto& d : ctx.devices()) present += d.id == UsbId{0x046d, 0xc219} ? 1 : 0;
    EXPECT_EQ(static_cast<std::size_t>(arrivals.load()), present);  // enumerated at registration
  } else {
    try {
      ctx.watch(std::nullopt, [](UsbId, bool) {});
      FAIL() << "watch() accepted without hotplug support";
    } catch (const UsbError& e) {
      EXPECT_NE(std::string(e.what()).find("hotplug unsupported"), std::string::npos) << e.what();
    }
  }
}

TEST(GamepadUri, ParsesVidPidAndAuto) {
  EXPECT_FALSE(parseGamepadUri("usb:auto").has_value());
  const auto id = parseGamepadUri("usb:046d:C219");
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(id->vendor, 0x046d);
  EXPECT_EQ(id->product, 0xc219);
  for (const char* bad : {"usb:", "usb:46d:c219", "usb:046d", "usb:046d:c21g", "hid:046d:c219", "usb:046d:c2190"}) {
    try {
      (void)parseGamepadUri(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const UsbError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace linenav::usb
