// SPDX-License-Identifier: MIT
// ARCOS codec against frames derived by hand, round trips, and resynchronisation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"

namespace linenav::pioneer {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytesOf(const Frame& f) { return Bytes(f.bytes.begin(), f.bytes.begin() + static_cast<long>(f.size)); }

TEST(ArcosCodec, BarePulseIsFaFb030000) {
  // Body [00]: no full word, the odd last byte 0x00 XORed into 0 -> checksum 00 00.
  EXPECT_EQ(bytesOf(encodePacket(command::kPulse)), (Bytes{0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00}));
}

TEST(ArcosCodec, SyncFramesMatchHandDerivedBytes) {
  // SYNC1: body [01] -> 0 ^ 0x01 = 0x0001. SYNC2: body [02] -> 0x0002.
  EXPECT_EQ(bytesOf(encodePacket(command::kSync1)), (Bytes{0xFA, 0xFB, 0x03, 0x01, 0x00, 0x01}));
  EXPECT_EQ(bytesOf(encodePacket(command::kSync2)), (Bytes{0xFA, 0xFB, 0x03, 0x02, 0x00, 0x02}));
  // E_STOP: body [37] -> 0x0037.
  EXPECT_EQ(bytesOf(encodePacket(command::kEStop)), (Bytes{0xFA, 0xFB, 0x03, 0x37, 0x00, 0x37}));
}

TEST(ArcosCodec, IntegerArgumentsMatchHandDerivedBytes) {
  // ENABLE 1: body 04 3B 01 00 -> 0x043B + 0x0100 = 0x053B.
  EXPECT_EQ(bytesOf(encodePacket(command::kEnable, std::int16_t{1})),
            (Bytes{0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x01, 0x00, 0x05, 0x3B}));
  // VEL 300 mm/s: 300 = 0x012C, little-endian 2C 01; 0x0B3B + 0x2C01 = 0x373C.
  EXPECT_EQ(bytesOf(encodePacket(command::kVel, std::int16_t{300})),
            (Bytes{0xFA, 0xFB, 0x06, 0x0B, 0x3B, 0x2C, 0x01, 0x37, 0x3C}));
  // RVEL -20 deg/s: negative type 0x1B, magnitude 20 = 14 00; 0x151B + 0x1400 = 0x291B.
  EXPECT_EQ(bytesOf(encodePacket(command::kRVel, std::int16_t{-20})),
            (Bytes{0xFA, 0xFB, 0x06, 0x15, 0x1B, 0x14, 0x00, 0x29, 0x1B}));
}

TEST(ArcosCodec, Vel2PacksLeftHighRightLowInTwentyMillimetreSteps) {
  const ModelParams m;  // P3-DX: 20 mm/s per step
  // left +0.1 m/s = +5 steps (05), right -0.1 m/s = -5 steps (FB): word 0x05FB >= 0.
  // Body 20 3B FB 05 -> 0x203B + 0xFB05 = 0x11B40, masked 0x1B40.
  EXPECT_EQ(bytesOf(encodePacket(command::kVel2, vel2Argument(0.1, -0.1, m))),
            (Bytes{0xFA, 0xFB, 0x06, 0x20, 0x3B, 0xFB, 0x05, 0x1B, 0x40}));
  // left -0.1 (FB), right +0.1 (05): word 0xFB05 is int16 -1275, sent as 1B + 1275 (FB 04).
  // Body 20 1B FB 04 -> 0x201B + 0xFB04 = 0x11B1F, masked 0x1B1F.
  EXPECT_EQ(bytesOf(encodePacket(command::kVel2, vel2Argument(-0.1, 0.1, m))),
            (Bytes{0xFA, 0xFB, 0x06, 0x20, 0x1B, 0xFB, 0x04, 0x1B, 0x1F}));
}

TEST(ArcosCodec, StringArgumentMatchesHandDerivedBytes) {
  // Command 13 "hi": length 7 (type, 2B, length, 'h', 'i', two checksum bytes); body
  // 0D 2B 02 68 69 -> 0x0D2B + 0x0268 = 0x0F93, odd last byte 0x69 XORed in: 0x0FFA.
  const auto f = encodePacket(13, std::string_view("hi"));
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(bytesOf(*f), (Bytes{0xFA, 0xFB, 0x07, 0x0D, 0x2B, 0x02, 0x68, 0x69, 0x0F, 0xFA}));
  EXPECT_FALSE(encodePacket(13, std::string(kMaxStringArgument + 1, 'x')).has_value());
}

TEST(ArcosCodec, EveryCommandRoundTripsWithItsArgument) {
  const std::uint8_t ids[] = {command::kPulse, command::kOpen, command::kClose, command::kEnable, command::kSetA,
                              command::kSetV,  command::kSetO, command::kSetRV, command::kVel,    command::kConfig,
                              command::kRVel,  command::kSetRA, command::kSonar, command::kStop,  command::kVel2,
                              command::kEStop};
  const std::int16_t values[] = {0, 1, -1, 255, 256, -256, 1000, -1000, 32767, -32767, -32768};
  for (std::uint8_t id : ids) {
    Packet p;
    const Frame bare = encodePacket(id);
    ASSERT_EQ(decodePacket(bare.view(), p).status, DecodeStatus::kPacket);
    auto c = decodeCommand(p);
    ASSERT_TRUE(c.has_value());
    EXPECT_EQ(c->id, id);
    EXPECT_EQ(c->argument, Command::Argument::kNone);
    for (std::int16_t v : values) {
      const Frame f = encodePacket(id, v);
      const DecodeResult r = decodePacket(f.view(), p);
      ASSERT_EQ(r.status, DecodeStatus::kPacket) << int(id) << " " << v;
      EXPECT_EQ(r.consumed, f.size);
      c = decodeCommand(p);
      ASSERT_TRUE(c.has_value());
      EXPECT_EQ(c->id, id);
      EXPECT_EQ(c->argument, Command::Argument::kInteger);
      EXPECT_EQ(c->value, v) << "command " << int(id);
    }
  }
  Packet p;
  const auto s = encodePacket(command::kConfig, std::string_view("linenav"));
  ASSERT_EQ(decodePacket(s->view(), p).status, DecodeStatus::kPacket);
  const auto c = decodeCommand(p);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->argument, Command::Argument::kString);
  EXPECT_EQ(c->text, "linenav");
}

TEST(ArcosCodec, SiConversionsRoundTripThroughArguments) {
  const ModelParams m;
  EXPECT_EQ(velocityArgument(0.3, m), 300);
  EXPECT_EQ(velocityArgument(-0.25, m), -250);
  EXPECT_EQ(velocityArgument(10.0, m), 2200);  // the model's absolute limit
  EXPECT_EQ(rotVelocityArgument(std::numbers::pi / 2, m), 90);
  EXPECT_EQ(rotVelocityArgument(-0.2, m), -11);  // -11.46 deg/s rounds to -11
  EXPECT_NEAR(rotVelocityFromArgument(90), std::numbers::pi / 2, 1e-12);
  for (double l : {-2.5, -1.0, -0.1, 0.0, 0.04, 0.5, 2.54}) {
    for (double r : {-2.56, -0.3, 0.0, 0.02, 1.0, 2.5}) {
      const WheelSpeeds w = wheelsFromVel2(vel2Argument(l, r, m), m);
      // The P3-DX limit (2.2 m/s) binds before the step range (-128..127 x 20 mm/s).
      EXPECT_NEAR(w.left, std::clamp(l, -2.2, 2.2), 0.0101) << l << " " << r;
      EXPECT_NEAR(w.right, std::clamp(r, -2.2, 2.2), 0.0101) << l << " " << r;
    }
  }
}

TEST(ArcosCodec, MalformedArgumentsAreRejected) {
  Packet p;
  p.type = command::kVel;
  p.size = 2;
  p.payload[0] = argument::kPositive;  // integer cut short
  EXPECT_FALSE(decodeCommand(p).has_value());
  p.size = 3;
  p.payload[0] = 0x42;  // unknown argument type
  EXPECT_FALSE(decodeCommand(p).has_value());
  p.payload[0] = argument::kString;
  p.payload[1] = 9;  // string longer than the packet
  EXPECT_FALSE(decodeCommand(p).has_value());
}

TEST(ArcosDecoder, NeedsMoreForPartialFramesAndConsumesNothing) {
  const Frame f = encodePacket(command::kVel, std::int16_t{300});
  Packet p;
  for (std::size_t n = 0; n < f.size; ++n) {
    const DecodeResult r = decodePacket({f.bytes.data(), n}, p);
    EXPECT_EQ(r.status, DecodeStatus::kNeedMore) << n;
    EXPECT_EQ(r.consumed, 0u);
  }
}

TEST(ArcosDecoder, ResynchronisesAfterGarbageAndCountsBadFrames) {
  Bytes stream = {0x00, 0x13, 0xFA, 0x42, 0xFB, 0x77};  // 6 garbage bytes, one a lone 0xFA
  const Frame vel = encodePacket(command::kVel, std::int16_t{300});
  stream.insert(stream.end(), vel.bytes.begin(), vel.bytes.begin() + static_cast<long>(vel.size));
  Frame bad = encodePacket(command::kRVel, std::int16_t{-20});
  bad.bytes[bad.size - 1] ^= 0x01;  // checksum off by one bit
  stream.insert(stream.end(), bad.bytes.begin(), bad.bytes.begin() + static_cast<long>(bad.size));
  stream.insert(stream.end(), {0xFA, 0xFB, 0x02});  // length 2 is impossible
  const Frame pulse = encodePacket(command::kPulse);
  stream.insert(stream.end(), pulse.bytes.begin(), pulse.bytes.begin() + static_cast<long>(pulse.size));

  PacketDecoder d;
  std::vector<std::uint8_t> types;
  // Byte by byte, the hardest way for the stream to arrive.
  for (std::uint8_t b : stream) d.feed({&b, 1}, [&](const Packet& p) { types.push_back(p.type); });
  EXPECT_EQ(types, (std::vector<std::uint8_t>{command::kVel, command::kPulse}));
  EXPECT_EQ(d.counters().packets, 2u);
  EXPECT_EQ(d.counters().bad_checksum, 1u);
  EXPECT_EQ(d.counters().bad_length, 1u);
  // 6 leading bytes + the rest of the bad frame after its first byte + "FB 02" after the
  // bad-length header's first byte.
  EXPECT_EQ(d.counters().garbage_bytes, 6u + (bad.size - 1) + 2u);
  EXPECT_EQ(d.buffered(), 0u);
}

TEST(ArcosDecoder, FindsARealFrameThatStartsInsideACorruptedOne) {
  // A header whose length byte claims more than arrives: the real frame after it must
  // still be decoded once the claimed length has passed and its checksum fails.
  Bytes stream = {0xFA, 0xFB, 0x0A, 0x0B};
  const Frame vel = encodePacket(command::kVel, std::int16_t{-5});
  for (int i = 0; i < 3; ++i) stream.insert(stream.end(), vel.bytes.begin(), vel.bytes.begin() + static_cast<long>(vel.size));
  PacketDecoder d;
  int found = 0;
  d.feed(stream, [&](const Packet& p) {
    if (p.type == command::kVel) ++found;
  });
  EXPECT_EQ(found, 3);
  EXPECT_EQ(d.counters().bad_checksum, 1u);
}

TEST(ArcosDecoder, LongRandomStreamNeverOverflowsAndKeepsDecoding) {
  std::uint32_t x = 12345;
  auto next = [&x] {
    x = x * 1664525u + 1013904223u;
    return static_cast<std::uint8_t>(x >> 24);
  };
  PacketDecoder d;
  int good = 0;
  const Frame f = encodePacket(command::kRVel, std::int16_t{77});
  for (int round = 0; round < 2000; ++round) {
    Bytes noise(next() % 40);
    for (auto& b : noise) b = next();
    d.feed(noise, [](const Packet&) {});
    d.feed(f.view(), [&](const Packet& p) {
      if (p.type == command::kRVel && decodeCommand(p) && decodeCommand(p)->value == 77) ++good;
    });
    ASSERT_LT(d.buffered(), 2 * kMaxFrame);
  }
  // Noise may swallow a frame now and then (a fake header whose length spans it), but
  // nearly all must come through.
  EXPECT_GT(good, 1900);
}

}  // namespace
}  // namespace linenav::pioneer
