// SPDX-License-Identifier: MIT
// The gamepad supervisor thread: open on arrival or retry, replace a gamepad that ended.
#include "linenav/drivers/usb/gamepad_supervisor.hpp"

#include <algorithm>

#include "linenav/core/thread.hpp"

namespace linenav::usb {

GamepadSupervisor::GamepadSupervisor(Opener open, TeleopConfig config, core::Duration retry_interval)
    : open_(std::move(open)), retry_interval_(retry_interval), sink_(std::make_shared<TeleopSink>(Teleop(config))) {
  thread_ = core::startThread({"gamepad-sup", std::nullopt, std::nullopt}, [this](std::stop_token stop) { run(stop); });
}

GamepadSupervisor::~GamepadSupervisor() {
  thread_.request_stop();
  if (thread_.joinable()) thread_.join();
}

std::string GamepadSupervisor::lastError() const {
  return std::string(error_.load().text.data());
}

void GamepadSupervisor::run(std::stop_token stop) {
  const auto note = [this](const std::string& what) {
    Text t;
    std::copy_n(what.begin(), std::min(what.size(), t.text.size() - 1), t.text.begin());
    error_.store(t);
  };
  std::unique_ptr<Gamepad> pad;
  core::Timestamp last_attempt{};
  while (!stop.stop_requested()) {
    if (pad && !pad->running()) {
      note(pad->lastProblem());
      pad.reset();  // it already published Disconnected
    }
    if (!pad) {
      const core::Timestamp t = core::now();
      if (arrived_->exchange(false, std::memory_order_acq_rel) || t - last_attempt >= retry_interval_) {
        last_attempt = t;
        try {
          pad = std::make_unique<Gamepad>(open_(), TeleopConfig{}, sink_);
          connections_.fetch_add(1, std::memory_order_relaxed);
        } catch (const std::exception& e) {
          note(e.what());
        }
      }
    }
    core::sleepUntil(core::now() + std::chrono::milliseconds(10));
  }
}

std::unique_ptr<GamepadSupervisor> superviseGamepad(UsbContext& context, const std::string& uri, TeleopConfig config) {
  const std::optional<UsbId> filter = parseGamepadUri(uri);  // bad address: fail now
  auto supervisor = std::make_unique<GamepadSupervisor>([&context, uri] { return context.openGamepad(uri); }, config);
  if (context.hotplugSupported()) {
    context.watch(filter, [signal = supervisor->arrivalSignal()](UsbId id, bool arrived) {
      if (arrived && modelFor(id)) signal->store(true, std::memory_order_release);
    });
  }
  return supervisor;
}

}  // namespace linenav::usb
