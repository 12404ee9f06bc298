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

#include "linenav/drivers/usb/gamepad_link.hpp"
#include "linenav/drivers/usb/teleop.hpp"

namespace linenav::usb {

// Single-writer seqlock over a trivially copyable value, stored as relaxed atomic words so
// concurrent copies are not data races.
template <typename T>
class Seqlock {
  static_assert(std::is_trivially_copyable_v<T>);
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  explicit Seqlock(const T& initial = T{}) noexcept { store(initial); }

  // Each data word is a release store, so a reader that sees any word of this update
  // also sees the odd sequence stored before it and retries. (No fences: TSan does not
  // model them.)
  void store(const T& value) noexcept {
    std::array<std::uint64_t, kWords> words{};
    std::memcpy(words.data(), static_cast<const void*>(&value), sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    for (std::size_t i = 0; i < kWords; ++i) data_[i].store(words[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  // Acquire loads of the words keep the re-check of the sequence after them.
  [[nodiscard]] T load() const noexcept {
    std::array<std::uint64_t, kWords> words{};
    for (;;) {
      const std::uint64_t before = seq_.load(std::memory_order_acquire);
      for (std::size_t i = 0; i < kWords; ++i) words[i] = data_[i].load(std::memory_order_acquire);
      if ((before & 1) == 0 && seq_.load(std::memory_order_acquire) == before) break;
    }
    T value{};
    std::memcpy(static_cast<void*>(&value), words.data(), sizeof(T));  // T is trivially copyable
    return value;
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> data_{};
};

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
