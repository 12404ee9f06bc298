// SPDX-License-Identifier: MIT
// A gamepad read on its own thread: interrupt reads from a GamepadLink, reports decoded for
// the link's model, the Teleop rules applied, and the result published through a seqlock
// so the teach-mode loop reads (v, omega) without locks.
//
// An unplug (ReadResult::NoDevice, i.e. LIBUSB_ERROR_NO_DEVICE) marks the pad disconnected
// at once (output() returns zero motion from then on) and ends the thread. Malformed
// reports and read errors are counted; they never refresh the report age, so a pad that
// only sends garbage goes stale and stops the robot within report_timeout.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>

#include "linenav/core/seqlock.hpp"
#include "linenav/drivers/usb/gamepad_link.hpp"
#include "linenav/drivers/usb/teleop.hpp"

namespace linenav::usb {

// The project's single-writer snapshot (core/seqlock.hpp).
using core::Seqlock;

struct GamepadCounters {
  std::uint64_t reports = 0;    // decoded input reports
  std::uint64_t not_input = 0;  // well-formed messages that carry no input (LED, rumble status)
  std::uint64_t malformed = 0;
  std::uint64_t read_errors = 0;
};

// Where a gamepad publishes its Teleop state. Shared by successive Gamepads of one
// supervisor so the e-stop and release counts survive a re-plug.
using TeleopSink = Seqlock<Teleop>;

class Gamepad {
 public:
  // Throws UsbError naming the vendor and product ID when the model is unknown. With a
  // sink, the state continues from what the sink holds (its counters) and is published
  // there (its config applies); otherwise a private one starting from `config`.
  explicit Gamepad(std::unique_ptr<GamepadLink> link, TeleopConfig config = {},
                   std::shared_ptr<TeleopSink> sink = nullptr);
  ~Gamepad();
  Gamepad(const Gamepad&) = delete;
  Gamepad& operator=(const Gamepad&) = delete;

  // Thread-safe, lock-free.
  [[nodiscard]] TeleopOutput output(core::Timestamp now = core::now()) const noexcept;
  [[nodiscard]] GamepadCounters counters() const noexcept;
  [[nodiscard]] GamepadModel model() const noexcept { return model_; }
  [[nodiscard]] UsbId id() const noexcept { return id_; }
  [[nodiscard]] bool running() const noexcept { return running_.load(std::memory_order_acquire); }
  // Last malformed-report or read-error message (for logs; not on the hot path).
  [[nodiscard]] std::string lastProblem() const;
  [[nodiscard]] std::string describe() const { return description_; }

 private:
  void run(std::stop_token stop);

  std::unique_ptr<GamepadLink> link_;
  UsbId id_;
  GamepadModel model_;
  std::string description_;
  std::shared_ptr<TeleopSink> published_;
  Teleop writer_state_;  // owned by the reader thread
  std::atomic<std::uint64_t> reports_{0}, not_input_{0}, malformed_{0}, read_errors_{0};
  std::atomic<bool> running_{true};
  // Problem text is written by the reader and read rarely; a seqlock of a fixed buffer.
  struct ProblemText {
    std::array<char, 160> text{};
  };
  Seqlock<ProblemText> problem_;
  std::jthread thread_;
};

}  // namespace linenav::usb
