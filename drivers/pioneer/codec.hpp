// SPDX-License-Identifier: MIT
// ARCOS packet codec: bytes in, typed packets out, and back. No I/O, no allocation, no
// dependency beyond the standard library, so the decoder can be fuzzed on its own.
//
// A frame is 0xFA 0xFB, a length byte N (the bytes after it, checksum included), then N
// bytes: the command or packet type, its data, and a 16-bit checksum sent high byte first.
// The checksum adds the bytes from the type byte to the end of the data as big-endian
// 16-bit words (masked to 16 bits after each add) and XORs an odd last byte into the sum.
// Command arguments: 0x3B + uint16 little-endian for an integer >= 0, 0x1B + the
// magnitude for one < 0, 0x2B + a length byte + the characters for a string.
//
// Everything here is in robot units; the SI conversion lives in model.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace linenav::pioneer {

inline constexpr std::uint8_t kHeader0 = 0xFA;
inline constexpr std::uint8_t kHeader1 = 0xFB;
// The length byte counts at least the type byte and the checksum. ARCOS never sends more
// than about 200 bytes; the ceiling keeps a whole frame within 255 bytes.
inline constexpr std::size_t kMinLength = 3;
inline constexpr std::size_t kMaxLength = 252;
inline constexpr std::size_t kMaxFrame = 3 + kMaxLength;
inline constexpr std::size_t kMaxPayload = kMaxLength - 3;
// A string argument also spends the argument-type and length bytes.
inline constexpr std::size_t kMaxStringArgument = kMaxPayload - 2;

// Client command numbers (the host's side of the protocol).
namespace command {
inline constexpr std::uint8_t kSync0 = 0;  // the same numbers double as PULSE/OPEN/CLOSE
inline constexpr std::uint8_t kSync1 = 1;  // once the connection is open
inline constexpr std::uint8_t kSync2 = 2;
inline constexpr std::uint8_t kPulse = 0;
inline constexpr std::uint8_t kOpen = 1;
inline constexpr std::uint8_t kClose = 2;
inline constexpr std::uint8_t kEnable = 4;
inline constexpr std::uint8_t kSetA = 5;
inline constexpr std::uint8_t kSetV = 6;
inline constexpr std::uint8_t kSetO = 7;
inline constexpr std::uint8_t kSetRV = 10;
inline constexpr std::uint8_t kVel = 11;
inline constexpr std::uint8_t kConfig = 18;
inline constexpr std::uint8_t kRVel = 21;
inline constexpr std::uint8_t kSetRA = 23;
inline constexpr std::uint8_t kSonar = 28;  // 0: all sonar off, otherwise on
inline constexpr std::uint8_t kStop = 29;
inline constexpr std::uint8_t kVel2 = 32;
inline constexpr std::uint8_t kSonarCycle = 48;  // ms between firings within a sonar array
inline constexpr std::uint8_t kEStop = 55;
}  // namespace command

// Server packet types (the controller's side).
namespace packet_type {
inline constexpr std::uint8_t kSipStopped = 0x32;
inline constexpr std::uint8_t kSipMoving = 0x33;
inline constexpr std::uint8_t kConfig = 0x20;
[[nodiscard]] constexpr bool isStandardSip(std::uint8_t type) noexcept {
  return type == kSipStopped || type == kSipMoving;
}
}  // namespace packet_type

namespace argument {
inline constexpr std::uint8_t kPositive = 0x3B;
inline constexpr std::uint8_t kNegative = 0x1B;
inline constexpr std::uint8_t kString = 0x2B;
}  // namespace argument

// One encoded frame, header to checksum.
struct Frame {
  std::array<std::uint8_t, kMaxFrame> bytes{};
  std::size_t size = 0;
  [[nodiscard]] std::span<const std::uint8_t> view() const noexcept { return {bytes.data(), size}; }
};

// One decoded packet: the type byte and the data between it and the checksum.
struct Packet {
  std::uint8_t type = 0;
  std::size_t size = 0;
  std::array<std::uint8_t, kMaxPayload> payload{};
  [[nodiscard]] std::span<const std::uint8_t> data() const noexcept { return {payload.data(), size}; }
};

// The checksum of the bytes from the type byte to the end of the data.
[[nodiscard]] std::uint16_t checksum(std::span<const std::uint8_t> body) noexcept;

// A frame of the given type and raw data; nullopt when the data exceed kMaxPayload.
[[nodiscard]] std::optional<Frame> encodePacket(std::uint8_t type, std::span<const std::uint8_t> data) noexcept;
// A command without argument (SYNC0..2, PULSE, OPEN, CLOSE, STOP, E_STOP, ...).
[[nodiscard]] Frame encodePacket(std::uint8_t command) noexcept;
// A command with an integer argument, sign-and-magnitude as ARCOS wants it.
[[nodiscard]] Frame encodePacket(std::uint8_t command, std::int16_t value) noexcept;
// A command with a string argument; nullopt when longer than kMaxStringArgument.
[[nodiscard]] std::optional<Frame> encodePacket(std::uint8_t command, std::string_view text) noexcept;

enum class DecodeStatus : std::uint8_t {
  kPacket,       // `out` holds a packet; `consumed` bytes form its frame
  kNeedMore,     // the bytes are the start of a frame; nothing consumed
  kGarbage,      // `consumed` bytes before the next possible header were skipped
  kBadLength,    // a header with an impossible length byte; its first byte was skipped
  kBadChecksum,  // a frame whose checksum does not match; its first byte was skipped
};

struct DecodeResult {
  DecodeStatus status = DecodeStatus::kNeedMore;
  std::size_t consumed = 0;
};

// Decodes the first frame at the front of `bytes`. On a bad length or checksum only the
// first header byte is consumed, so a real frame that starts inside a corrupted one is
// still found on the next call (resynchronisation). Never reads outside `bytes`.
[[nodiscard]] DecodeResult decodePacket(std::span<const std::uint8_t> bytes, Packet& out) noexcept;

struct DecoderCounters {
  std::uint64_t packets = 0;
  std::uint64_t garbage_bytes = 0;
  std::uint64_t bad_length = 0;
  std::uint64_t bad_checksum = 0;
  [[nodiscard]] std::uint64_t badPackets() const noexcept { return bad_length + bad_checksum; }
};

// Streaming decoder over decodePacket: feed bytes as they arrive, get packets out. Holds
// at most two frames' worth of bytes; bad frames are dropped and counted.
class PacketDecoder {
 public:
  // Calls on_packet(const Packet&) for every packet completed by `bytes`.
  template <typename OnPacket>
  void feed(std::span<const std::uint8_t> bytes, OnPacket&& on_packet) {
    while (!bytes.empty()) {
      const std::size_t n = std::min(bytes.size(), buffer_.size() - fill_);
      for (std::size_t i = 0; i < n; ++i) buffer_[fill_ + i] = bytes[i];
      fill_ += n;
      bytes = bytes.subspan(n);
      drain(on_packet);
    }
  }

  [[nodiscard]] const DecoderCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::size_t buffered() const noexcept { return fill_; }
  void reset() noexcept { fill_ = 0; }

 private:
  template <typename OnPacket>
  void drain(OnPacket& on_packet) {
    std::size_t start = 0;
    for (;;) {
      const DecodeResult r = decodePacket({buffer_.data() + start, fill_ - start}, packet_);
      if (r.status == DecodeStatus::kNeedMore) break;
      start += r.consumed;
      count(r);
      if (r.status == DecodeStatus::kPacket) on_packet(static_cast<const Packet&>(packet_));
    }
    compact(start);
  }
  void count(const DecodeResult& r) noexcept;
  void compact(std::size_t start) noexcept;

  // Two frames: a partial frame never fills the buffer, so feed always makes progress.
  std::array<std::uint8_t, 2 * kMaxFrame> buffer_{};
  std::size_t fill_ = 0;
  Packet packet_;
  DecoderCounters counters_;
};

// A command as the controller sees it (what the simulated Pioneer decodes).
struct Command {
  enum class Argument : std::uint8_t { kNone, kInteger, kString };
  std::uint8_t id = 0;
  Argument argument = Argument::kNone;
  int value = 0;              // kInteger: -65535 .. 65535
  std::string_view text;      // kString: points into the packet it was decoded from
};

// Splits a command packet into its number and argument; nullopt when the argument bytes
// are malformed (unknown argument type, truncated integer, string longer than the packet).
[[nodiscard]] std::optional<Command> decodeCommand(const Packet& packet) noexcept;

}  // namespace linenav::pioneer
