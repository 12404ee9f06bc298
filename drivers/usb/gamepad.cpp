// SPDX-License-Identifier: MIT
// The gamepad reader thread.
#include "linenav/drivers/usb/gamepad.hpp"

#include <algorithm>

#include "linenav/core/thread.hpp"

namespace linenav::usb {

Gamepad::Gamepad(std::unique_ptr<GamepadLink> link, TeleopConfig config, std::shared_ptr<TeleopSink> sink)
    : link_(std::move(link)),
      id_(link_->id()),
      model_(requireModel(id_)),
      description_(std::string(name(model_)) + " " + toString(id_) + " " + link_->describe()),
      published_(sink ? std::move(sink) : std::make_shared<TeleopSink>(Teleop(config))),
      writer_state_(published_->load()) {
  thread_ = core::startThread({"gamepad", std::nullopt, std::nullopt}, [this](std::stop_token stop) { run(stop); });
}

Gamepad::~Gamepad() {
  thread_.request_stop();
  if (thread_.joinable()) thread_.join();
}

TeleopOutput Gamepad::output(core::Timestamp now) const noexcept {
  return published_->load().output(now);
}

GamepadCounters Gamepad::counters() const noexcept {
  return {reports_.load(std::memory_order_relaxed), not_input_.load(std::memory_order_relaxed),
          malformed_.load(std::memory_order_relaxed), read_errors_.load(std::memory_order_relaxed)};
}

std::string Gamepad::lastProblem() const {
  return std::string(problem_.load().text.data());
}

void Gamepad::run(std::stop_token stop) {
  std::array<std::uint8_t, 64> buffer{};
  const auto note = [this](const std::string& what) {
    ProblemText p;
    const std::size_t n = std::min(what.size(), p.text.size() - 1);
    std::copy_n(what.begin(), n, p.text.begin());
    problem_.store(p);
  };
  // Short reads keep the stop request and the staleness rule responsive.
  const core::Duration poll =
      std::min<core::Duration>(writer_state_.config().report_timeout / 4, std::chrono::milliseconds(50));
  while (!stop.stop_requested()) {
    const ReadResult r = link_->read(buffer, poll);
    switch (r.status) {
      case ReadResult::Status::Ok: {
        const DecodedReport d = decodeReport(model_, std::span<const std::uint8_t>(buffer.data(), r.size));
        if (d.kind == DecodedReport::Kind::State) {
          writer_state_.onReport(d.state, core::now());
          published_->store(writer_state_);
          reports_.fetch_add(1, std::memory_order_relaxed);
        } else if (d.kind == DecodedReport::Kind::NotInput) {
          not_input_.fetch_add(1, std::memory_order_relaxed);
        } else {
          malformed_.fetch_add(1, std::memory_order_relaxed);
          note(d.problem);
        }
        break;
      }
      case ReadResult::Status::Timeout:
        break;
      case ReadResult::Status::NoDevice:
        writer_state_.onDisconnect();
        published_->store(writer_state_);
        note(r.error.empty() ? "device gone" : r.error);
        running_.store(false, std::memory_order_release);
        return;
      case ReadResult::Status::Error:
        read_errors_.fetch_add(1, std::memory_order_relaxed);
        note(r.error);
        core::sleepUntil(core::now() + poll);  // a failing endpoint must not become a busy loop
        break;
    }
  }
  running_.store(false, std::memory_order_release);
}

}  // namespace linenav::usb
