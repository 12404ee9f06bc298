// SPDX-License-Identifier: MIT
// Properties of the ARCOS decoder on arbitrary bytes:
// - decodePacket always makes progress (consumes >= 1 byte unless it needs more) and
//   never consumes more than it was given;
// - a decoded packet re-encodes to exactly the bytes it was decoded from;
// - a parsed SIP re-encodes and parses to the same fields; a decoded integer command
//   re-encodes to the same frame when its value fits the encoder;
// - the streaming PacketDecoder, fed in uneven chunks, finds the same packets and counts
//   the same faults as decoding the whole buffer at once.
#include "decoder_fuzz_body.hpp"

#include <cstring>
#include <span>

#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/sip.hpp"

namespace linenav::fuzz {

namespace {

using namespace linenav::pioneer;

bool sameSip(const Sip& a, const Sip& b) {
  if (a.type != b.type || a.x != b.x || a.y != b.y || a.heading != b.heading || a.left_velocity != b.left_velocity ||
      a.right_velocity != b.right_velocity || a.battery_decivolts != b.battery_decivolts ||
      a.stall_bumpers != b.stall_bumpers || a.control != b.control || a.flags != b.flags || a.compass != b.compass ||
      a.sonar_count != b.sonar_count || a.tail_fields != b.tail_fields) {
    return false;
  }
  for (std::size_t i = 0; i < a.sonar_count; ++i) {
    if (a.sonar[i].index != b.sonar[i].index || a.sonar[i].range != b.sonar[i].range) return false;
  }
  return a.battery_x10 == b.battery_x10 && a.rot_velocity_decideg == b.rot_velocity_decideg &&
         a.fault_flags == b.fault_flags;
}

std::string checkPacket(const Packet& p, std::span<const std::uint8_t> frame) {
  const auto again = encodePacket(p.type, p.data());
  if (!again || again->size != frame.size() || std::memcmp(again->bytes.data(), frame.data(), frame.size()) != 0) {
    return "a decoded packet does not re-encode to its own frame";
  }
  if (const auto sip = parseSip(p)) {
    // Sonar readings beyond kMaxSonar are dropped by design; the rest must survive.
    const Frame f = encodeSip(*sip);
    Packet q;
    if (decodePacket(f.view(), q).status != DecodeStatus::kPacket) return "an encoded SIP does not decode";
    const auto back = parseSip(q);
    if (!back || !sameSip(*sip, *back)) return "a SIP does not survive encode/parse";
    (void)Odometry().update(*sip);
  }
  if (const auto cmd = decodeCommand(p)) {
    if (cmd->argument == Command::Argument::kInteger && cmd->value >= -32768 && cmd->value <= 32767 &&
        p.size == 3 && !(cmd->value == 0 && p.payload[0] == argument::kNegative)) {
      const Frame f = encodePacket(p.type, static_cast<std::int16_t>(cmd->value));
      if (f.size != frame.size() || std::memcmp(f.bytes.data(), frame.data(), f.size) != 0) {
        return "an integer command does not re-encode to its own frame";
      }
    }
  }
  (void)parseIdentity(p);
  return {};
}

}  // namespace

std::string checkArcosDecoder(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> all(data, size);
  DecoderCounters whole;
  std::size_t pos = 0;
  Packet p;
  while (pos < size) {
    const DecodeResult r = decodePacket(all.subspan(pos), p);
    if (r.status == DecodeStatus::kNeedMore) {
      if (r.consumed != 0) return "kNeedMore consumed bytes";
      break;
    }
    if (r.consumed == 0) return "no progress on a decision";
    if (r.consumed > size - pos) return "consumed more bytes than given";
    switch (r.status) {
      case DecodeStatus::kPacket: {
        ++whole.packets;
        const std::string broken = checkPacket(p, all.subspan(pos, r.consumed));
        if (!broken.empty()) return broken;
        break;
      }
      case DecodeStatus::kGarbage: whole.garbage_bytes += r.consumed; break;
      case DecodeStatus::kBadLength: ++whole.bad_length; break;
      case DecodeStatus::kBadChecksum: ++whole.bad_checksum; break;
      case DecodeStatus::kNeedMore: break;
    }
    pos += r.consumed;
  }

  // The same bytes in chunks whose sizes come from the data itself.
  PacketDecoder stream;
  std::uint64_t streamed = 0;
  std::size_t at = 0;
  std::size_t k = 0;
  while (at < size) {
    const std::size_t chunk = std::min<std::size_t>(size - at, 1 + data[k++ % size] % 67);
    stream.feed(all.subspan(at, chunk), [&](const Packet&) { ++streamed; });
    at += chunk;
    if (stream.buffered() >= 2 * kMaxFrame) return "stream buffer overflow";
  }
  const DecoderCounters& c = stream.counters();
  if (streamed != whole.packets || c.packets != whole.packets || c.bad_length != whole.bad_length ||
      c.bad_checksum != whole.bad_checksum || c.garbage_bytes != whole.garbage_bytes) {
    return "the streaming decoder disagrees with the whole-buffer decode";
  }
  return {};
}

}  // namespace linenav::fuzz
