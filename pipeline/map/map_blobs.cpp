// SPDX-License-Identifier: MIT
// The binary lines format of map_blobs.hpp.
#include "linenav/pipeline/map/map_blobs.hpp"

#include <cstring>

#include "linenav/pipeline/features/line_geometry.hpp"

namespace linenav::map::detail {

namespace {

constexpr char kMagic[8] = {'L', 'N', 'V', 'L', 'I', 'N', 'E', 'S'};
constexpr std::uint32_t kLinesVersion = 1;
constexpr std::size_t kHeaderBytes = 8 + 4 * 4 + 4 * 2;

void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putF32(std::vector<std::uint8_t>& out, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  putU32(out, v);
}
std::uint32_t getU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
float getF32(const std::uint8_t* p) {
  const std::uint32_t v = getU32(p);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}

}  // namespace

std::vector<std::uint8_t> encodeLines(const features::Features& f) {
  const auto count = static_cast<std::uint32_t>(f.segments.size());
  const auto row = static_cast<std::uint32_t>(f.descriptors.empty() ? 0 : f.descriptors.cols);
  if (!f.descriptors.empty() && (f.descriptors.rows != static_cast<int>(count) || f.descriptors.type() != CV_8U)) {
    throw MapError("key image features: descriptors must be CV_8U with one row per segment (" +
                   std::to_string(f.descriptors.rows) + " rows for " + std::to_string(count) + " segments)");
  }
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderBytes + count * (16 + row));
  out.insert(out.end(), kMagic, kMagic + 8);
  putU32(out, kLinesVersion);
  putU32(out, count);
  putU32(out, f.kind == features::DescriptorKind::FastLbd ? 1U : 0U);
  putU32(out, row);
  putU32(out, static_cast<std::uint32_t>(f.width));
  putU32(out, static_cast<std::uint32_t>(f.height));
  for (const features::Segment& s : f.segments) {
    putF32(out, s.a.x);
    putF32(out, s.a.y);
    putF32(out, s.b.x);
    putF32(out, s.b.y);
  }
  for (int r = 0; r < f.descriptors.rows; ++r) {
    const std::uint8_t* p = f.descriptors.ptr<std::uint8_t>(r);
    out.insert(out.end(), p, p + row);
  }
  return out;
}

features::Features decodeLines(const std::vector<std::uint8_t>& bytes, const core::Intrinsics& K, std::size_t expected,
                               const std::string& where) {
  auto bad = [&](const std::string& what) -> MapError { return MapError(where + ": " + what); };
  if (bytes.size() < kHeaderBytes) throw bad("truncated: " + std::to_string(bytes.size()) + " bytes, header needs 32");
  if (std::memcmp(bytes.data(), kMagic, 8) != 0) throw bad("not a linenav lines file (bad magic at byte 0)");
  const std::uint32_t version = getU32(bytes.data() + 8);
  if (version != kLinesVersion) {
    throw bad("lines format version " + std::to_string(version) + " (byte 8): this build reads version " +
              std::to_string(kLinesVersion));
  }
  const std::uint32_t count = getU32(bytes.data() + 12);
  const std::uint32_t kind = getU32(bytes.data() + 16);
  const std::uint32_t row = getU32(bytes.data() + 20);
  if (kind > 1) throw bad("descriptor kind " + std::to_string(kind) + " at byte 16: expected 0 or 1");
  if (count != expected) {
    throw bad(std::to_string(count) + " segments in the file (byte 12) but map.yaml says " + std::to_string(expected));
  }
  const std::size_t need = kHeaderBytes + static_cast<std::size_t>(count) * (16 + row);
  if (bytes.size() != need) {
    throw bad("size " + std::to_string(bytes.size()) + " bytes, " + std::to_string(count) + " segments of " +
              std::to_string(row) + "-byte descriptors need " + std::to_string(need));
  }
  features::Features f;
  f.kind = kind == 1 ? features::DescriptorKind::FastLbd : features::DescriptorKind::OpenCvLbd;
  f.width = static_cast<int>(getU32(bytes.data() + 24));
  f.height = static_cast<int>(getU32(bytes.data() + 28));
  f.segments.reserve(count);
  const std::uint8_t* p = bytes.data() + kHeaderBytes;
  for (std::uint32_t i = 0; i < count; ++i, p += 16) {
    const cv::Point2f a(getF32(p), getF32(p + 4));
    const cv::Point2f b(getF32(p + 8), getF32(p + 12));
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y) || a == b) {
      throw bad("segment " + std::to_string(i) + " at byte " + std::to_string(p - bytes.data()) +
                " has degenerate or non-finite endpoints");
    }
    f.segments.push_back(features::makeSegment(a, b, K));
  }
  f.descriptors.create(static_cast<int>(count), static_cast<int>(row), CV_8U);
  for (std::uint32_t i = 0; i < count && row > 0; ++i, p += row) {
    std::memcpy(f.descriptors.ptr<std::uint8_t>(static_cast<int>(i)), p, row);
  }
  return f;
}

}  // namespace linenav::map::detail
