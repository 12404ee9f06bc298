// SPDX-License-Identifier: MIT
// The real USB side of the gamepad, on libusb-1.0: a context with its event thread,
// hotplug notification (or a clear "hotplug unsupported" when the platform has none),
// enumeration, and the GamepadLink over a device's interrupt IN endpoint.
//
// Addresses (docs/architecture.md, "Device addresses"): usb:VID:PID (hex, e.g.
// usb:046d:c219) or usb:auto (the first connected device of a supported model).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "linenav/drivers/usb/gamepad_link.hpp"
#include "linenav/drivers/usb/usb_error.hpp"

struct libusb_context;

namespace linenav::usb {

// Parses usb:VID:PID / usb:auto; nothing for auto. Throws UsbError naming the address.
[[nodiscard]] std::optional<UsbId> parseGamepadUri(const std::string& uri);

struct UsbDeviceInfo {
  UsbId id;
  int bus = 0;
  int address = 0;
};

class UsbContext {
 public:
  // libusb_init; throws UsbError with libusb's reason.
  UsbContext();
  ~UsbContext();
  UsbContext(const UsbContext&) = delete;
  UsbContext& operator=(const UsbContext&) = delete;

  [[nodiscard]] bool hotplugSupported() const noexcept;
  [[nodiscard]] std::vector<UsbDeviceInfo> devices() const;

  // Calls `event(id, arrived)` on the context's event thread for devices matching `filter`
  // (all when empty), including those already present. Throws UsbError("hotplug
  // unsupported ...") where the platform has no hotplug; callers then poll devices().
  // One watch per context; the watch ends with the context.
  void watch(std::optional<UsbId> filter, std::function<void(UsbId, bool arrived)> event);
  [[nodiscard]] bool watching() const noexcept { return hotplug_handle_ >= 0; }

  // Opens the gamepad an address names. Throws UsbError: no such device connected (with
  // what is connected), unknown model (vendor and product ID named), cannot claim.
  [[nodiscard]] std::unique_ptr<GamepadLink> openGamepad(const std::string& uri);

  [[nodiscard]] libusb_context* raw() const noexcept { return ctx_; }

 private:
  libusb_context* ctx_ = nullptr;
  int hotplug_handle_ = -1;
  std::function<void(UsbId, bool)> event_;
  std::atomic<bool> stop_events_{false};
  std::thread events_;
};

}  // namespace linenav::usb
