// SPDX-License-Identifier: MIT
// Keeps a gamepad connected across unplugs: opens one when it arrives (a hotplug event, or
// a periodic retry where hotplug is unavailable), and when it goes away the published
// state says Disconnected at once (zero motion) until the next one reports. The e-stop
// and release counts carry over, so a press just before an unplug is not forgotten.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "linenav/drivers/usb/gamepad.hpp"
#include "linenav/drivers/usb/libusb_gamepad.hpp"

namespace linenav::usb {

class GamepadSupervisor {
 public:
  // Returns an opened link or throws UsbError saying why there is none.
  using Opener = std::function<std::unique_ptr<GamepadLink>()>;

  GamepadSupervisor(Opener open, TeleopConfig config = {}, core::Duration retry_interval = std::chrono::seconds(1));
  ~GamepadSupervisor();
  GamepadSupervisor(const GamepadSupervisor&) = delete;
  GamepadSupervisor& operator=(const GamepadSupervisor&) = delete;

  // A matching device arrived: try to open it now rather than at the next retry.
  void deviceArrived() noexcept { arrived_->store(true, std::memory_order_release); }
  // The same signal as a shared flag, for callbacks that may outlive the supervisor.
  [[nodiscard]] std::shared_ptr<std::atomic<bool>> arrivalSignal() const noexcept { return arrived_; }

  // Lock-free; safe from any thread.
  [[nodiscard]] TeleopOutput output(core::Timestamp now = core::now()) const noexcept {
    return sink_->load().output(now);
  }
  [[nodiscard]] std::uint64_t connections() const noexcept { return connections_.load(std::memory_order_relaxed); }
  // Why the last open failed, or the last gamepad's last problem.
  [[nodiscard]] std::string lastError() const;

 private:
  void run(std::stop_token stop);

  Opener open_;
  core::Duration retry_interval_;
  std::shared_ptr<TeleopSink> sink_;
  std::shared_ptr<std::atomic<bool>> arrived_ = std::make_shared<std::atomic<bool>>(true);  // try once at start
  std::atomic<std::uint64_t> connections_{0};
  struct Text {
    std::array<char, 200> text{};
  };
  Seqlock<Text> error_;
  std::jthread thread_;
};

// Production wiring: libusb hotplug (when the platform has it) for `uri` (usb:VID:PID or
// usb:auto) feeding deviceArrived(), and UsbContext::openGamepad as the opener. The
// context must outlive the supervisor.
[[nodiscard]] std::unique_ptr<GamepadSupervisor> superviseGamepad(UsbContext& context, const std::string& uri,
                                                                  TeleopConfig config = {});

}  // namespace linenav::usb
