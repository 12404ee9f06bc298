// SPDX-License-Identifier: MIT
// SIP layout, odometry unwrapping, SYNC2 identity and model selection.
#include "linenav/drivers/pioneer/sip.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <span>
#include <vector>

namespace linenav::pioneer {
namespace {

Packet packetOf(const Frame& f) {
  Packet p;
  EXPECT_EQ(decodePacket(f.view(), p).status, DecodeStatus::kPacket);
  return p;
}

TEST(Sip, FieldsSitWhereTheLayoutSays) {
  Sip s;
  s.type = packet_type::kSipMoving;
  s.x = 0x1234;
  s.y = 0x7FFF;
  s.heading = 1024;  // a quarter turn
  s.left_velocity = -100;
  s.right_velocity = 250;
  s.battery_decivolts = 128;
  s.stall_bumpers = 0x0101 | (0x05 << 9);  // both stalls, front bumpers 0b101
  s.flags = 0x0001;
  s.sonar_count = 1;
  s.sonar[0] = {3, 1500};
  const Frame f = encodeSip(s);
  // Header, length, type, then x = 34 12, y = FF 7F, heading = 00 04, left = 9C FF.
  ASSERT_GE(f.size, 14u);
  EXPECT_EQ(f.bytes[3], 0x33);
  EXPECT_EQ(f.bytes[4], 0x34);
  EXPECT_EQ(f.bytes[5], 0x12);
  EXPECT_EQ(f.bytes[6], 0xFF);
  EXPECT_EQ(f.bytes[7], 0x7F);
  EXPECT_EQ(f.bytes[8], 0x00);
  EXPECT_EQ(f.bytes[9], 0x04);
  EXPECT_EQ(f.bytes[10], 0x9C);
  EXPECT_EQ(f.bytes[11], 0xFF);
  // 19 bytes up to and including the sonar count + 3 per reading + the type byte + 5
  // framing bytes (header 2, length 1, checksum 2).
  EXPECT_EQ(f.size, 19u + 3u + 1u + 5u);

  const auto p = parseSip(packetOf(f));
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->x, 0x1234);
  EXPECT_EQ(p->y, 0x7FFF);
  EXPECT_EQ(p->heading, 1024);
  EXPECT_EQ(p->left_velocity, -100);
  EXPECT_EQ(p->right_velocity, 250);
  EXPECT_EQ(p->battery_decivolts, 128);
  EXPECT_TRUE(p->leftStall());
  EXPECT_TRUE(p->rightStall());
  EXPECT_EQ(p->frontBumpers(), 0x05);
  EXPECT_EQ(p->rearBumpers(), 0x00);
  EXPECT_TRUE(p->motorsEnabled());
  ASSERT_EQ(p->sonar_count, 1);
  EXPECT_EQ(p->sonar[0].index, 3);
  EXPECT_EQ(p->sonar[0].range, 1500);
  EXPECT_EQ(p->tail_fields, 0);
}

TEST(Sip, TailRoundTripsAndTruncatedSipsAreRejected) {
  Sip s;
  s.tail_fields = 5;
  s.battery_x10 = 131;
  s.rot_velocity_decideg = -455;
  s.fault_flags = 0x0102;
  s.sonar_count = 16;
  for (int i = 0; i < 16; ++i) s.sonar[static_cast<std::size_t>(i)] = {static_cast<std::uint8_t>(i), 5000};
  const Packet p = packetOf(encodeSip(s));
  const auto back = parseSip(p);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->tail_fields, 5);
  EXPECT_EQ(back->battery_x10, 131);
  EXPECT_EQ(back->rot_velocity_decideg, -455);
  EXPECT_EQ(back->fault_flags, 0x0102);
  EXPECT_EQ(back->sonar_count, 16);

  Packet cut = p;
  cut.size = 10;  // ends inside the fixed part
  EXPECT_FALSE(parseSip(cut).has_value());
  Packet other = p;
  other.type = 0x20;
  EXPECT_FALSE(parseSip(other).has_value());
}

TEST(Sip, SonarReadingsRoundTripInFiringOrder) {
  Sip s;
  s.x = 1200;
  s.heading = 300;
  // The readings of one SIP period: two per array, in the order they fired.
  const SonarReading fired[] = {{2, 1834}, {10, 5000}, {3, 0}, {11, 65535}, {7, 412}, {15, 1}};
  for (const SonarReading& r : fired) s.sonar[s.sonar_count++] = r;
  const auto back = parseSip(packetOf(encodeSip(s)));
  ASSERT_TRUE(back.has_value());
  EXPECT_FALSE(back->sonar_malformed);
  EXPECT_EQ(back->sonar_dropped, 0);
  ASSERT_EQ(back->sonar_count, 6);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(back->sonar[i].index, fired[i].index) << i;
    EXPECT_EQ(back->sonar[i].range, fired[i].range) << i;
  }
  EXPECT_EQ(back->x, 1200);
  EXPECT_EQ(back->heading, 300);
  // No readings (SONAR 0): a count of zero and nothing else.
  Sip quiet;
  const auto none = parseSip(packetOf(encodeSip(quiet)));
  ASSERT_TRUE(none.has_value());
  EXPECT_EQ(none->sonar_count, 0);
  EXPECT_FALSE(none->sonar_malformed);
}

// A SIP's data after the type byte: the 18-byte fixed part, then what `tail` holds.
Packet sipWithSonarSection(const std::vector<std::uint8_t>& tail) {
  std::vector<std::uint8_t> data(18, 0);
  data[0] = 0x10;  // x = 16
  data.insert(data.end(), tail.begin(), tail.end());
  const auto f = encodePacket(packet_type::kSipMoving, std::span<const std::uint8_t>(data.data(), data.size()));
  EXPECT_TRUE(f.has_value());
  return packetOf(*f);
}

TEST(Sip, MalformedSonarSectionIsDroppedAndCountedTheRestKept) {
  // Count 5 but only one reading and a byte follow: the section runs past the data.
  const auto p = parseSip(sipWithSonarSection({5, 3, 0xE8, 0x03, 0x00}));
  ASSERT_TRUE(p.has_value()) << "the fixed part is still good";
  EXPECT_EQ(p->x, 16);
  EXPECT_TRUE(p->sonar_malformed);
  EXPECT_EQ(p->sonar_count, 0);
  EXPECT_EQ(p->sonar_dropped, 5);
  EXPECT_EQ(p->tail_fields, 0) << "where the tail starts is unknown";
  // A count with no readings at all.
  const auto q = parseSip(sipWithSonarSection({200}));
  ASSERT_TRUE(q.has_value());
  EXPECT_TRUE(q->sonar_malformed);
  EXPECT_EQ(q->sonar_dropped, 200);
  // More readings than a SIP holds: the first kMaxSonar are kept, the rest counted.
  std::vector<std::uint8_t> many = {40};
  for (int i = 0; i < 40; ++i) many.insert(many.end(), {static_cast<std::uint8_t>(i), 0x10, 0x00});
  const auto r = parseSip(sipWithSonarSection(many));
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->sonar_malformed);
  EXPECT_EQ(r->sonar_count, kMaxSonar);
  EXPECT_EQ(r->sonar_dropped, 40 - kMaxSonar);
  EXPECT_EQ(r->sonar[31].index, 31);
}

TEST(Model, Pioneer3DxSonarRingIsSymmetricAndNumberedLikeArcos) {
  const ModelParams m;
  ASSERT_EQ(m.sonar.size(), 16u);
  EXPECT_EQ(m.sonar_count, 16);
  EXPECT_EQ(m.sonar_front_count, 8);
  constexpr double kDeg = std::numbers::pi / 180.0;
  EXPECT_NEAR(m.sonar[0].heading, 90 * kDeg, 1e-12);   // front array from left ...
  EXPECT_NEAR(m.sonar[7].heading, -90 * kDeg, 1e-12);  // ... to right
  EXPECT_NEAR(m.sonar[11].heading, -170 * kDeg, 1e-12);
  for (std::size_t i = 0; i < 8; ++i) {
    const SonarTransducer& a = m.sonar[i];
    const SonarTransducer& b = m.sonar[7 - i];  // mirror image across the x axis
    EXPECT_NEAR(a.x, b.x, 1e-12);
    EXPECT_NEAR(a.y, -b.y, 1e-12);
    EXPECT_NEAR(a.heading, -b.heading, 1e-12);
    EXPECT_GT(a.x, 0.0) << "front array ahead of the axle";
    EXPECT_LT(m.sonar[8 + i].x, 0.0) << "rear array behind it";
    EXPECT_LT(std::hypot(a.x, a.y), m.radius_m) << "inside the body";
  }
}

TEST(Odometry, UnwrapsFifteenBitPositionsAcrossTheBoundary) {
  const ModelParams m;
  Odometry odo(m);
  Sip s;
  s.x = 0x7FF0;  // -16 mm, sign-extended on the first SIP
  s.y = 100;
  EXPECT_NEAR(odo.update(s).x, -0.016, 1e-12);
  s.x = 0x0010;  // +32 mm further: wrapped through zero
  EXPECT_NEAR(odo.update(s).x, 0.016, 1e-12);
  // Drive 40 m forward in 50 mm steps: more than one full 32.768 m wrap.
  std::uint16_t raw = s.x;
  for (int i = 0; i < 800; ++i) {
    raw = static_cast<std::uint16_t>((raw + 50) & 0x7FFF);
    s.x = raw;
    (void)odo.update(s);
  }
  EXPECT_NEAR(odo.pose().x, 0.016 + 40.0, 1e-9);
  EXPECT_NEAR(odo.pose().y, 0.1, 1e-12);
}

TEST(Odometry, UsesTheModelsDistanceAndAngleFactors) {
  ModelParams old = modelFor("Pioneer", "p3dx");
  EXPECT_DOUBLE_EQ(old.dist_conv_mm, 0.485);
  EXPECT_TRUE(old.known);
  Odometry odo(old);
  Sip s;
  s.x = 1000;
  s.heading = 2048;  // half a turn
  const core::Pose2 p = odo.update(s);
  EXPECT_NEAR(p.x, 0.485, 1e-12);
  EXPECT_NEAR(std::abs(p.theta), std::numbers::pi, 1e-9);
  EXPECT_NEAR(ModelParams{}.angle_conv_rad, 0.001534, 1e-6);

  const ModelParams sh = modelFor("Pioneer", "P3DX-SH");
  EXPECT_TRUE(sh.known);
  EXPECT_DOUBLE_EQ(sh.dist_conv_mm, 1.0);
  const ModelParams unknown = modelFor("Pioneer", "p3at-sh");
  EXPECT_FALSE(unknown.known);
  EXPECT_DOUBLE_EQ(unknown.dist_conv_mm, 1.0);
}

TEST(Sip, HeadingAndPositionUnitsRoundTrip) {
  const ModelParams m;
  EXPECT_EQ(headingUnits(0.0, m), 0);
  EXPECT_EQ(headingUnits(std::numbers::pi / 2, m), 1024);
  EXPECT_EQ(headingUnits(-std::numbers::pi / 2, m), 3072);
  EXPECT_EQ(headingUnits(2 * std::numbers::pi - 1e-6, m), 0);
  EXPECT_EQ(positionUnits(-0.001, m), 0x7FFF);
  EXPECT_EQ(positionUnits(1.234, m), 1234);
}

TEST(Identity, Sync2ReplyCarriesNameClassSubclass) {
  const auto f = encodeIdentity("alice", "Pioneer", "p3dx-sh");
  ASSERT_TRUE(f.has_value());
  Packet p;
  ASSERT_EQ(decodePacket(f->view(), p).status, DecodeStatus::kPacket);
  EXPECT_EQ(p.type, command::kSync2);
  const Identity id = parseIdentity(p);
  EXPECT_STREQ(id.name.data(), "alice");
  EXPECT_STREQ(id.robot_class.data(), "Pioneer");
  EXPECT_STREQ(id.subclass.data(), "p3dx-sh");
  // Missing strings stay empty rather than reading past the packet.
  p.size = 3;
  const Identity cut = parseIdentity(p);
  EXPECT_STREQ(cut.name.data(), "ali");
  EXPECT_STREQ(cut.robot_class.data(), "");
}

}  // namespace
}  // namespace linenav::pioneer
