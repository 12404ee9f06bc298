// SPDX-License-Identifier: MIT
// libusb context, hotplug, enumeration and the interrupt-endpoint GamepadLink.
#include "linenav/drivers/usb/libusb_gamepad.hpp"

#include <libusb.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace linenav::usb {

namespace {

std::string usbErrorText(int code) {
  return std::string(libusb_error_name(code)) + " (" + libusb_strerror(code) + ")";
}

bool parseHex16(const std::string& s, std::uint16_t& out) {
  if (s.size() != 4) return false;
  char* end = nullptr;
  const unsigned long v = std::strtoul(s.c_str(), &end, 16);
  if (end != s.c_str() + s.size()) return false;
  out = static_cast<std::uint16_t>(v);
  return true;
}

// HID class request SET_IDLE: ask a HID pad to repeat its report every `ms` even when
// nothing changes, so a held dead-man keeps proving the link is alive.
void setHidIdle(libusb_device_handle* h, int interface_number, int ms) {
  const std::uint16_t duration = static_cast<std::uint16_t>(std::clamp(ms / 4, 1, 255));
  const auto request_type =
      static_cast<std::uint8_t>(static_cast<int>(LIBUSB_ENDPOINT_OUT) | static_cast<int>(LIBUSB_REQUEST_TYPE_CLASS) |
                                static_cast<int>(LIBUSB_RECIPIENT_INTERFACE));
  (void)libusb_control_transfer(h, request_type, 0x0a, static_cast<std::uint16_t>(duration << 8),
                                static_cast<std::uint16_t>(interface_number), nullptr, 0, 100);
}

class LibusbGamepadLink final : public GamepadLink {
 public:
  LibusbGamepadLink(libusb_device_handle* h, UsbId id, int interface_number, unsigned char endpoint, bool reattach)
      : handle_(h), id_(id), interface_(interface_number), endpoint_(endpoint), reattach_(reattach) {}
  ~LibusbGamepadLink() override {
    libusb_release_interface(handle_, interface_);
    if (reattach_) libusb_attach_kernel_driver(handle_, interface_);
    libusb_close(handle_);
  }

  UsbId id() const override { return id_; }
  std::string describe() const override {
    char s[64];
    std::snprintf(s, sizeof s, "interface %d, endpoint 0x%02x", interface_, endpoint_);
    return s;
  }

  ReadResult read(std::span<std::uint8_t> buffer, core::Duration timeout) override {
    int transferred = 0;
    const auto ms = std::max<long long>(1, std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count());
    const int rc = libusb_interrupt_transfer(handle_, endpoint_, buffer.data(), static_cast<int>(buffer.size()),
                                             &transferred, static_cast<unsigned>(ms));
    ReadResult r;
    if (rc == 0) {
      r.status = ReadResult::Status::Ok;
      r.size = static_cast<std::size_t>(transferred);
    } else if (rc == LIBUSB_ERROR_TIMEOUT) {
      r.status = ReadResult::Status::Timeout;
    } else if (rc == LIBUSB_ERROR_NO_DEVICE) {
      r.status = ReadResult::Status::NoDevice;
      r.error = "gamepad " + toString(id_) + ": " + usbErrorText(rc);
    } else {
      r.status = ReadResult::Status::Error;
      r.error = "gamepad " + toString(id_) + ": interrupt read: " + usbErrorText(rc);
      if (rc == LIBUSB_ERROR_PIPE) libusb_clear_halt(handle_, endpoint_);
    }
    return r;
  }

 private:
  libusb_device_handle* handle_;
  UsbId id_;
  int interface_;
  unsigned char endpoint_;
  bool reattach_;
};

int LIBUSB_CALL onHotplug(libusb_context*, libusb_device* device, libusb_hotplug_event event, void* user_data) {
  auto* fn = static_cast<std::function<void(UsbId, bool)>*>(user_data);
  libusb_device_descriptor d{};
  if (libusb_get_device_descriptor(device, &d) == 0 && *fn) {
    (*fn)(UsbId{d.idVendor, d.idProduct}, event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED);
  }
  return 0;  // keep the callback registered
}

}  // namespace

std::optional<UsbId> parseGamepadUri(const std::string& uri) {
  const std::string expected = "gamepad address '" + uri + "': expected usb:VID:PID (4 hex digits each) or usb:auto";
  if (uri.rfind("usb:", 0) != 0) throw UsbError(expected);
  const std::string rest = uri.substr(4);
  if (rest == "auto") return std::nullopt;
  const auto colon = rest.find(':');
  UsbId id;
  if (colon == std::string::npos || !parseHex16(rest.substr(0, colon), id.vendor) ||
      !parseHex16(rest.substr(colon + 1), id.product)) {
    throw UsbError(expected);
  }
  return id;
}

UsbContext::UsbContext() {
  const int rc = libusb_init(&ctx_);
  if (rc != 0) {
    ctx_ = nullptr;
    throw UsbError("libusb_init failed: " + usbErrorText(rc));
  }
}

UsbContext::~UsbContext() {
  if (hotplug_handle_ >= 0) libusb_hotplug_deregister_callback(ctx_, hotplug_handle_);  // wakes the event loop
  stop_events_.store(true, std::memory_order_release);
  if (events_.joinable()) events_.join();
  if (ctx_ != nullptr) libusb_exit(ctx_);
}

bool UsbContext::hotplugSupported() const noexcept {
  return libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0;
}

std::vector<UsbDeviceInfo> UsbContext::devices() const {
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx_, &list);
  if (n < 0) throw UsbError("libusb_get_device_list failed: " + usbErrorText(static_cast<int>(n)));
  std::vector<UsbDeviceInfo> out;
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0) continue;
    out.push_back({UsbId{d.idVendor, d.idProduct}, libusb_get_bus_number(list[i]), libusb_get_device_address(list[i])});
  }
  libusb_free_device_list(list, 1);
  return out;
}

void UsbContext::watch(std::optional<UsbId> filter, std::function<void(UsbId, bool)> event) {
  if (!hotplugSupported()) {
    throw UsbError("hotplug unsupported by libusb on this platform: poll UsbContext::devices() instead");
  }
  if (hotplug_handle_ >= 0) throw UsbError("hotplug: this context already has a watch");
  event_ = std::move(event);
  libusb_hotplug_callback_handle handle = 0;
  const int rc = libusb_hotplug_register_callback(
      ctx_, static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED | LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
      LIBUSB_HOTPLUG_ENUMERATE, filter ? filter->vendor : LIBUSB_HOTPLUG_MATCH_ANY,
      filter ? filter->product : LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY, &onHotplug, &event_, &handle);
  if (rc != 0) throw UsbError("hotplug registration failed: " + usbErrorText(rc));
  hotplug_handle_ = handle;
  events_ = std::thread([this] {
    while (!stop_events_.load(std::memory_order_acquire)) {
      timeval tv{0, 100000};
      libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
    }
  });
}

std::unique_ptr<GamepadLink> UsbContext::openGamepad(const std::string& uri) {
  const std::optional<UsbId> wanted = parseGamepadUri(uri);
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx_, &list);
  if (n < 0) throw UsbError("gamepad " + uri + ": libusb_get_device_list failed: " + usbErrorText(static_cast<int>(n)));
  libusb_device* chosen = nullptr;
  UsbId chosen_id;
  std::string seen;
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0) continue;
    const UsbId id{d.idVendor, d.idProduct};
    seen += (seen.empty() ? "" : ", ") + toString(id);
    if (chosen == nullptr && (wanted ? id == *wanted : modelFor(id).has_value())) {
      chosen = libusb_ref_device(list[i]);
      chosen_id = id;
    }
  }
  libusb_free_device_list(list, 1);
  if (chosen == nullptr) {
    throw UsbError("gamepad " + uri + ": " +
                   (wanted ? "device " + toString(*wanted) + " is not connected"
                           : std::string("no supported gamepad is connected")) +
                   " (USB devices present: " + (seen.empty() ? "none" : seen) + ")");
  }
  try {
    (void)requireModel(chosen_id);  // an unknown model named by its IDs before we touch it
  } catch (...) {
    libusb_unref_device(chosen);
    throw;
  }

  // The first interrupt IN endpoint of the first interface that has one.
  libusb_config_descriptor* config = nullptr;
  int rc = libusb_get_active_config_descriptor(chosen, &config);
  if (rc != 0) {
    libusb_unref_device(chosen);
    throw UsbError("gamepad " + toString(chosen_id) + ": cannot read its configuration: " + usbErrorText(rc));
  }
  int iface = -1;
  unsigned char endpoint = 0;
  bool hid = false;
  for (int i = 0; i < config->bNumInterfaces && iface < 0; ++i) {
    const libusb_interface_descriptor& alt = config->interface[i].altsetting[0];
    for (int e = 0; e < alt.bNumEndpoints; ++e) {
      const libusb_endpoint_descriptor& ep = alt.endpoint[e];
      if ((ep.bmAttributes & LIBUSB_TRANSFER_TYPE_MASK) == LIBUSB_TRANSFER_TYPE_INTERRUPT &&
          (ep.bEndpointAddress & LIBUSB_ENDPOINT_DIR_MASK) == LIBUSB_ENDPOINT_IN) {
        iface = alt.bInterfaceNumber;
        endpoint = ep.bEndpointAddress;
        hid = alt.bInterfaceClass == LIBUSB_CLASS_HID;
        break;
      }
    }
  }
  libusb_free_config_descriptor(config);
  if (iface < 0) {
    libusb_unref_device(chosen);
    throw UsbError("gamepad " + toString(chosen_id) + ": no interrupt IN endpoint");
  }
  libusb_device_handle* h = nullptr;
  rc = libusb_open(chosen, &h);
  libusb_unref_device(chosen);
  if (rc != 0) throw UsbError("gamepad " + toString(chosen_id) + ": cannot open: " + usbErrorText(rc));
  bool reattach = false;
  if (libusb_kernel_driver_active(h, iface) == 1) {
    rc = libusb_detach_kernel_driver(h, iface);
    if (rc != 0) {
      libusb_close(h);
      throw UsbError("gamepad " + toString(chosen_id) + ": cannot detach the kernel driver: " + usbErrorText(rc));
    }
    reattach = true;
  }
  rc = libusb_claim_interface(h, iface);
  if (rc != 0) {
    if (reattach) libusb_attach_kernel_driver(h, iface);
    libusb_close(h);
    throw UsbError("gamepad " + toString(chosen_id) + ": cannot claim interface " + std::to_string(iface) + ": " +
                   usbErrorText(rc));
  }
  if (hid) setHidIdle(h, iface, 100);
  return std::make_unique<LibusbGamepadLink>(h, chosen_id, iface, endpoint, reattach);
}

}  // namespace linenav::usb
