// SPDX-License-Identifier: MIT
// ARCOS packet codec; see codec.hpp for the frame layout.
#include "linenav/drivers/pioneer/codec.hpp"

#include <cstring>

namespace linenav::pioneer {

std::uint16_t checksum(std::span<const std::uint8_t> body) noexcept {
  std::uint32_t sum = 0;
  std::size_t i = 0;
  for (; i + 1 < body.size(); i += 2) {
    sum += (static_cast<std::uint32_t>(body[i]) << 8) | body[i + 1];
    sum &= 0xFFFF;
  }
  if (i < body.size()) sum ^= body[i];
  return static_cast<std::uint16_t>(sum);
}

std::optional<Frame> encodePacket(std::uint8_t type, std::span<const std::uint8_t> data) noexcept {
  if (data.size() > kMaxPayload) return std::nullopt;
  Frame f;
  f.bytes[0] = kHeader0;
  f.bytes[1] = kHeader1;
  f.bytes[2] = static_cast<std::uint8_t>(data.size() + 3);
  f.bytes[3] = type;
  if (!data.empty()) std::memcpy(&f.bytes[4], data.data(), data.size());
  const std::uint16_t sum = checksum({&f.bytes[3], data.size() + 1});
  f.bytes[4 + data.size()] = static_cast<std::uint8_t>(sum >> 8);
  f.bytes[5 + data.size()] = static_cast<std::uint8_t>(sum & 0xFF);
  f.size = data.size() + 6;
  return f;
}

Frame encodePacket(std::uint8_t command) noexcept { return *encodePacket(command, std::span<const std::uint8_t>{}); }

Frame encodePacket(std::uint8_t command, std::int16_t value) noexcept {
  const int magnitude = value < 0 ? -static_cast<int>(value) : value;
  const std::array<std::uint8_t, 3> data{value < 0 ? argument::kNegative : argument::kPositive,
                                         static_cast<std::uint8_t>(magnitude & 0xFF),
                                         static_cast<std::uint8_t>((magnitude >> 8) & 0xFF)};
  return *encodePacket(command, data);
}

std::optional<Frame> encodePacket(std::uint8_t command, std::string_view text) noexcept {
  if (text.size() > kMaxStringArgument) return std::nullopt;
  std::array<std::uint8_t, kMaxPayload> data{};
  data[0] = argument::kString;
  data[1] = static_cast<std::uint8_t>(text.size());
  if (!text.empty()) std::memcpy(&data[2], text.data(), text.size());
  return encodePacket(command, std::span<const std::uint8_t>(data.data(), text.size() + 2));
}

DecodeResult decodePacket(std::span<const std::uint8_t> bytes, Packet& out) noexcept {
  if (bytes.empty()) return {DecodeStatus::kNeedMore, 0};
  if (bytes[0] != kHeader0 || (bytes.size() >= 2 && bytes[1] != kHeader1)) {
    // Skip to the next byte that could start a header.
    std::size_t next = 1;
    while (next < bytes.size() && bytes[next] != kHeader0) ++next;
    return {DecodeStatus::kGarbage, next};
  }
  if (bytes.size() < 3) return {DecodeStatus::kNeedMore, 0};
  const std::size_t length = bytes[2];
  if (length < kMinLength || length > kMaxLength) return {DecodeStatus::kBadLength, 1};
  if (bytes.size() < 3 + length) return {DecodeStatus::kNeedMore, 0};
  const std::span<const std::uint8_t> body = bytes.subspan(3, length - 2);
  const std::uint16_t sent = static_cast<std::uint16_t>((bytes[1 + length] << 8) | bytes[2 + length]);
  if (checksum(body) != sent) return {DecodeStatus::kBadChecksum, 1};
  out.type = body[0];
  out.size = body.size() - 1;
  if (out.size > 0) std::memcpy(out.payload.data(), body.data() + 1, out.size);
  return {DecodeStatus::kPacket, 3 + length};
}

void PacketDecoder::count(const DecodeResult& r) noexcept {
  switch (r.status) {
    case DecodeStatus::kPacket: ++counters_.packets; break;
    case DecodeStatus::kGarbage: counters_.garbage_bytes += r.consumed; break;
    case DecodeStatus::kBadLength: ++counters_.bad_length; break;
    case DecodeStatus::kBadChecksum: ++counters_.bad_checksum; break;
    case DecodeStatus::kNeedMore: break;
  }
}

void PacketDecoder::compact(std::size_t start) noexcept {
  if (start == 0) return;
  fill_ -= start;
  if (fill_ > 0) std::memmove(buffer_.data(), buffer_.data() + start, fill_);
}

std::optional<Command> decodeCommand(const Packet& packet) noexcept {
  Command c;
  c.id = packet.type;
  const std::span<const std::uint8_t> d = packet.data();
  if (d.empty()) return c;
  switch (d[0]) {
    case argument::kPositive:
    case argument::kNegative: {
      if (d.size() < 3) return std::nullopt;
      const int magnitude = d[1] | (d[2] << 8);
      c.argument = Command::Argument::kInteger;
      c.value = d[0] == argument::kNegative ? -magnitude : magnitude;
      return c;
    }
    case argument::kString: {
      if (d.size() < 2 || static_cast<std::size_t>(d[1]) + 2 > d.size()) return std::nullopt;
      c.argument = Command::Argument::kString;
      c.text = std::string_view(reinterpret_cast<const char*>(d.data() + 2), d[1]);
      return c;
    }
    default:
      return std::nullopt;
  }
}

}  // namespace linenav::pioneer
