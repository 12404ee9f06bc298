// SPDX-License-Identifier: MIT
// Errors from USB devices: a missing or unknown device, a libusb failure, a bad address.
#pragma once

#include <stdexcept>

namespace linenav::usb {

class UsbError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace linenav::usb
