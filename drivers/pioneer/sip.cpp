// SPDX-License-Identifier: MIT
// SIP parsing and encoding, SYNC2 identity, odometry; see sip.hpp.
#include "linenav/drivers/pioneer/sip.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace linenav::pioneer {

namespace {

// Bounds-checked little-endian reader over a packet's data.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> d) noexcept : d_(d) {}
  [[nodiscard]] std::size_t left() const noexcept { return d_.size() - pos_; }
  std::uint8_t u8() noexcept { return d_[pos_++]; }
  std::uint16_t u16() noexcept {
    const std::uint16_t v = static_cast<std::uint16_t>(d_[pos_] | (d_[pos_ + 1] << 8));
    pos_ += 2;
    return v;
  }
  std::int16_t s16() noexcept { return static_cast<std::int16_t>(u16()); }

 private:
  std::span<const std::uint8_t> d_;
  std::size_t pos_ = 0;
};

class Writer {
 public:
  void u8(std::uint8_t v) noexcept {
    if (size_ < buf_.size()) buf_[size_++] = v;
  }
  void u16(std::uint16_t v) noexcept {
    u8(static_cast<std::uint8_t>(v & 0xFF));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void s16(std::int16_t v) noexcept { u16(static_cast<std::uint16_t>(v)); }
  [[nodiscard]] std::span<const std::uint8_t> view() const noexcept { return {buf_.data(), size_}; }

 private:
  std::array<std::uint8_t, kMaxPayload> buf_{};
  std::size_t size_ = 0;
};

constexpr std::size_t kFixedPart = 2 + 2 + 2 + 2 + 2 + 1 + 2 + 2 + 2 + 1 + 1;  // up to the sonar count

// Shortest difference between two 15-bit wrapping positions.
std::int64_t wrapDelta15(std::uint16_t from, std::uint16_t to) noexcept {
  int d = static_cast<int>(to) - static_cast<int>(from);
  if (d > 0x4000) d -= 0x8000;
  if (d < -0x4000) d += 0x8000;
  return d;
}

std::int64_t signExtend15(std::uint16_t v) noexcept {
  return (v & 0x4000) ? static_cast<std::int64_t>(v) - 0x8000 : v;
}

void copyString(std::array<char, 64>& dst, std::span<const std::uint8_t> src, std::size_t& pos) noexcept {
  std::size_t n = 0;
  while (pos < src.size() && src[pos] != 0) {
    if (n + 1 < dst.size()) dst[n++] = static_cast<char>(src[pos]);
    ++pos;
  }
  dst[n] = '\0';
  if (pos < src.size()) ++pos;  // the NUL
}

}  // namespace

std::optional<Sip> parseSip(const Packet& packet) noexcept {
  if (!packet_type::isStandardSip(packet.type)) return std::nullopt;
  Reader r(packet.data());
  if (r.left() < kFixedPart) return std::nullopt;
  Sip s;
  s.type = packet.type;
  s.x = r.u16() & 0x7FFF;
  s.y = r.u16() & 0x7FFF;
  s.heading = r.s16();
  s.left_velocity = r.s16();
  s.right_velocity = r.s16();
  s.battery_decivolts = r.u8();
  s.stall_bumpers = r.u16();
  s.control = r.s16();
  s.flags = r.u16();
  s.compass = r.u8();
  const std::size_t count = r.u8();
  if (r.left() < 3 * count) {
    s.sonar_malformed = true;
    s.sonar_dropped = static_cast<std::uint8_t>(count);
    return s;
  }
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t index = r.u8();
    const std::uint16_t range = r.u16();
    if (s.sonar_count < kMaxSonar) {
      s.sonar[s.sonar_count++] = {index, range};
    } else {
      ++s.sonar_dropped;
    }
  }
  if (r.left() >= 5) {
    s.analog_port = r.u16();
    s.analog = r.u8();
    s.digital_in = r.u8();
    s.digital_out = r.u8();
    s.tail_fields = 1;
  }
  if (s.tail_fields == 1 && r.left() >= 2) {
    s.battery_x10 = r.u16();
    s.tail_fields = 2;
  }
  if (s.tail_fields == 2 && r.left() >= 1) {
    s.charge_state = r.u8();
    s.tail_fields = 3;
  }
  if (s.tail_fields == 3 && r.left() >= 2) {
    s.rot_velocity_decideg = r.s16();
    s.tail_fields = 4;
  }
  if (s.tail_fields == 4 && r.left() >= 2) {
    s.fault_flags = r.u16();
    s.tail_fields = 5;
  }
  return s;
}

Frame encodeSip(const Sip& s) noexcept {
  Writer w;
  w.u16(s.x & 0x7FFF);
  w.u16(s.y & 0x7FFF);
  w.s16(s.heading);
  w.s16(s.left_velocity);
  w.s16(s.right_velocity);
  w.u8(s.battery_decivolts);
  w.u16(s.stall_bumpers);
  w.s16(s.control);
  w.u16(s.flags);
  w.u8(s.compass);
  const std::size_t count = std::min<std::size_t>(s.sonar_count, kMaxSonar);
  w.u8(static_cast<std::uint8_t>(count));
  for (std::size_t i = 0; i < count; ++i) {
    w.u8(s.sonar[i].index);
    w.u16(s.sonar[i].range);
  }
  if (s.tail_fields >= 1) {
    w.u16(s.analog_port);
    w.u8(s.analog);
    w.u8(s.digital_in);
    w.u8(s.digital_out);
  }
  if (s.tail_fields >= 2) w.u16(s.battery_x10);
  if (s.tail_fields >= 3) w.u8(s.charge_state);
  if (s.tail_fields >= 4) w.s16(s.rot_velocity_decideg);
  if (s.tail_fields >= 5) w.u16(s.fault_flags);
  // At most 18 + 3 * 32 + 12 bytes: always within kMaxPayload.
  return *encodePacket(s.type, w.view());
}

Identity parseIdentity(const Packet& packet) noexcept {
  Identity id;
  const std::span<const std::uint8_t> d = packet.data();
  std::size_t pos = 0;
  copyString(id.name, d, pos);
  copyString(id.robot_class, d, pos);
  copyString(id.subclass, d, pos);
  return id;
}

std::optional<Frame> encodeIdentity(std::string_view name, std::string_view robot_class,
                                    std::string_view subclass) noexcept {
  std::array<std::uint8_t, kMaxPayload> buf{};
  std::size_t n = 0;
  for (std::string_view s : {name, robot_class, subclass}) {
    if (n + s.size() + 1 > buf.size()) return std::nullopt;
    std::memcpy(buf.data() + n, s.data(), s.size());
    n += s.size();
    buf[n++] = 0;
  }
  return encodePacket(command::kSync2, std::span<const std::uint8_t>(buf.data(), n));
}

core::Pose2 Odometry::update(const Sip& sip) noexcept {
  if (!started_) {
    x_units_ = signExtend15(sip.x);
    y_units_ = signExtend15(sip.y);
    started_ = true;
  } else {
    x_units_ += wrapDelta15(last_x_, sip.x);
    y_units_ += wrapDelta15(last_y_, sip.y);
  }
  last_x_ = sip.x;
  last_y_ = sip.y;
  pose_.x = static_cast<double>(x_units_) * model_.dist_conv_mm / 1000.0;
  pose_.y = static_cast<double>(y_units_) * model_.dist_conv_mm / 1000.0;
  pose_.theta = core::wrapAngle(sip.heading * model_.angle_conv_rad);
  return pose_;
}

SipVelocities sipVelocities(const Sip& sip, const ModelParams& m) noexcept {
  SipVelocities v;
  v.left = sip.left_velocity * m.vel_conv_mm_s / 1000.0;
  v.right = sip.right_velocity * m.vel_conv_mm_s / 1000.0;
  v.v = 0.5 * (v.left + v.right);
  if (sip.tail_fields >= 4) {
    v.omega = sip.rot_velocity_decideg / 10.0 * std::numbers::pi / 180.0;
  } else {
    v.omega = 0.5 * (sip.right_velocity - sip.left_velocity) * m.vel_conv_mm_s * m.diff_conv;
  }
  return v;
}

std::uint16_t positionUnits(double metres, const ModelParams& m) noexcept {
  const long units = std::lround(metres * 1000.0 / m.dist_conv_mm);
  return static_cast<std::uint16_t>(units & 0x7FFF);
}

std::int16_t headingUnits(double theta, const ModelParams& m) noexcept {
  // ARCOS reports 0 .. 4095.
  const double turn = 2.0 * std::numbers::pi;
  double t = std::fmod(theta, turn);
  if (t < 0) t += turn;
  long units = std::lround(t / m.angle_conv_rad);
  const long per_turn = std::lround(turn / m.angle_conv_rad);
  if (units >= per_turn) units -= per_turn;
  return static_cast<std::int16_t>(units);
}

}  // namespace linenav::pioneer
