// SPDX-License-Identifier: MIT
// Grey PNG encoding with a fixed row filter and one Huffman-coded deflate block; see
// image_import_png.hpp. References: PNG specification (ISO/IEC 15948) sections 5, 9, 11.2;
// zlib format RFC 1950; deflate format RFC 1951 sections 3.2.2-3.2.7.
#include "linenav/drivers/camera/image_import_png.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <queue>
#include <stdexcept>
#include <utility>

namespace linenav::camera {

namespace {

void putU32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

// Filters one row of `n` bytes into `out` (its filter-type byte not included). `up` is the
// row above, all zeros for the first row, as the specification defines it.
void filterRow(PngFilter filter, const std::uint8_t* row, const std::uint8_t* up, std::uint8_t* out, int n) {
  switch (filter) {
    case PngFilter::none:
      std::memcpy(out, row, static_cast<std::size_t>(n));
      return;
    case PngFilter::sub:
      out[0] = row[0];
      for (int x = 1; x < n; ++x) out[x] = static_cast<std::uint8_t>(row[x] - row[x - 1]);
      return;
    case PngFilter::up:
      for (int x = 0; x < n; ++x) out[x] = static_cast<std::uint8_t>(row[x] - up[x]);
      return;
    case PngFilter::average:
      out[0] = static_cast<std::uint8_t>(row[0] - (up[0] >> 1));
      for (int x = 1; x < n; ++x) out[x] = static_cast<std::uint8_t>(row[x] - ((row[x - 1] + up[x]) >> 1));
      return;
    case PngFilter::paeth:
      out[0] = static_cast<std::uint8_t>(row[0] - up[0]);  // left and upper left are 0: the predictor is up
      for (int x = 1; x < n; ++x) {
        const int a = row[x - 1];
        const int b = up[x];
        const int c = up[x - 1];
        const int pa = std::abs(b - c);
        const int pb = std::abs(a - c);
        const int pc = std::abs(a + b - 2 * c);
        const int pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
        out[x] = static_cast<std::uint8_t>(row[x] - pred);
      }
      return;
  }
}

// Huffman code lengths of at most `limit` bits for the symbol frequencies `freq` (0 for an
// unused symbol). At least two symbols get a code, so the code is complete, as every
// inflater accepts. When the optimal code is deeper than `limit`, the frequencies are
// flattened (halved, kept >= 1) and the code rebuilt: a little longer on average, never
// invalid.
template <std::size_t N>
std::array<std::uint8_t, N> codeLengths(std::array<std::uint32_t, N> freq, int limit) {
  int used = static_cast<int>(std::count_if(freq.begin(), freq.end(), [](std::uint32_t f) { return f > 0; }));
  for (std::size_t i = 0; i < N && used < 2; ++i) {
    if (freq[i] == 0) {
      freq[i] = 1;
      ++used;
    }
  }
  while (true) {
    using Node = std::pair<std::uint64_t, int>;  // weight, node
    std::priority_queue<Node, std::vector<Node>, std::greater<>> heap;
    std::array<int, 2 * N> parent{};
    for (std::size_t i = 0; i < N; ++i) {
      if (freq[i] > 0) heap.emplace(freq[i], static_cast<int>(i));
    }
    int next = static_cast<int>(N);
    while (heap.size() > 1) {
      const Node a = heap.top();
      heap.pop();
      const Node b = heap.top();
      heap.pop();
      parent[static_cast<std::size_t>(a.second)] = next;
      parent[static_cast<std::size_t>(b.second)] = next;
      heap.emplace(a.first + b.first, next++);
    }
    const int root = heap.top().second;
    std::array<std::uint8_t, N> lengths{};
    int deepest = 0;
    for (std::size_t i = 0; i < N; ++i) {
      if (freq[i] == 0) continue;
      int depth = 0;
      for (int j = static_cast<int>(i); j != root; j = parent[static_cast<std::size_t>(j)]) ++depth;
      lengths[i] = static_cast<std::uint8_t>(depth);
      deepest = std::max(deepest, depth);
    }
    if (deepest <= limit) return lengths;
    for (std::uint32_t& f : freq) {
      if (f > 0) f = (f >> 1) | 1U;
    }
  }
}

// Canonical codes for `lengths` (RFC 1951 3.2.2), bit-reversed because deflate sends
// Huffman codes most significant bit first into a stream filled from the least significant
// bit. Entry: code | length << 16.
template <std::size_t N>
std::array<std::uint32_t, N> canonicalCodes(const std::array<std::uint8_t, N>& lengths) {
  std::array<int, 16> count{};
  for (const std::uint8_t l : lengths) ++count[l];
  count[0] = 0;
  std::array<std::uint32_t, 16> next{};
  std::uint32_t code = 0;
  for (int bits = 1; bits < 16; ++bits) {
    code = (code + static_cast<std::uint32_t>(count[static_cast<std::size_t>(bits - 1)])) << 1;
    next[static_cast<std::size_t>(bits)] = code;
  }
  std::array<std::uint32_t, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    const int len = lengths[i];
    if (len == 0) continue;
    const std::uint32_t c = next[static_cast<std::size_t>(len)]++;
    std::uint32_t reversed = 0;
    for (int b = 0; b < len; ++b) reversed |= ((c >> b) & 1U) << (len - 1 - b);
    out[i] = reversed | (static_cast<std::uint32_t>(len) << 16);
  }
  return out;
}

// Bits into bytes, least significant bit first (RFC 1951 3.1.1).
class BitWriter {
 public:
  explicit BitWriter(std::uint8_t* out) : out_(out) {}
  void put(std::uint32_t bits, int count) {
    acc_ |= static_cast<std::uint64_t>(bits) << filled_;
    filled_ += count;
    if (filled_ >= 32) {
      for (int i = 0; i < 4; ++i) *out_++ = static_cast<std::uint8_t>(acc_ >> (8 * i));
      acc_ >>= 32;
      filled_ -= 32;
    }
  }
  void code(std::uint32_t entry) { put(entry & 0xFFFFU, static_cast<int>(entry >> 16)); }
  // Pads to a byte boundary with zero bits; returns the end of the bytes written.
  std::uint8_t* flush() {
    while (filled_ > 0) {
      *out_++ = static_cast<std::uint8_t>(acc_);
      acc_ >>= 8;
      filled_ -= 8;
    }
    filled_ = 0;
    acc_ = 0;
    return out_;
  }

 private:
  std::uint8_t* out_;
  std::uint64_t acc_ = 0;
  int filled_ = 0;
};

constexpr std::size_t kLitLen = 257;  // literals 0-255 and end of block; no lengths used
constexpr std::size_t kCodeLengthSymbols = 19;
constexpr std::array<std::uint8_t, kCodeLengthSymbols> kCodeLengthOrder = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                                                           11, 4,  12, 3, 13, 2, 14, 1, 15};

// `raw` as one deflate block (literals only, dynamic Huffman codes), or as stored blocks if
// that is smaller (noise-like data). Writes at `out`, which holds at least
// raw.size() + 5 * (raw.size() / 65535 + 1) + 300 bytes; returns the end.
std::uint8_t* deflateLiterals(const std::vector<std::uint8_t>& raw, std::uint8_t* out) {
  std::array<std::uint32_t, kLitLen> freq{};
  for (const std::uint8_t b : raw) ++freq[b];
  freq[256] = 1;
  const std::array<std::uint8_t, kLitLen> lit_len = codeLengths(freq, 15);
  const std::array<std::uint32_t, kLitLen> lit_code = canonicalCodes(lit_len);
  // Two distance codes of one bit, unused: a complete code, as zlib itself writes for
  // literal-only blocks.
  std::array<std::uint8_t, kLitLen + 2> all_lengths{};
  std::copy(lit_len.begin(), lit_len.end(), all_lengths.begin());
  all_lengths[kLitLen] = 1;
  all_lengths[kLitLen + 1] = 1;
  std::array<std::uint32_t, kCodeLengthSymbols> cl_freq{};
  for (const std::uint8_t l : all_lengths) ++cl_freq[l];
  const std::array<std::uint8_t, kCodeLengthSymbols> cl_len = codeLengths(cl_freq, 7);
  const std::array<std::uint32_t, kCodeLengthSymbols> cl_code = canonicalCodes(cl_len);
  std::size_t hclen = kCodeLengthSymbols;
  while (hclen > 4 && cl_len[kCodeLengthOrder[hclen - 1]] == 0) --hclen;

  std::uint64_t bits = 3 + 5 + 5 + 4 + 3 * hclen;
  for (const std::uint8_t l : all_lengths) bits += cl_len[l];
  for (std::size_t s = 0; s < kLitLen; ++s) bits += static_cast<std::uint64_t>(freq[s]) * lit_len[s];
  const std::size_t stored_blocks = raw.size() / 65535 + 1;
  if (bits / 8 + 1 > raw.size() + 5 * stored_blocks) {
    for (std::size_t at = 0, block = 0; block < stored_blocks; ++block) {
      const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
      *out++ = block + 1 == stored_blocks ? 1 : 0;  // BFINAL, BTYPE 00, padding
      *out++ = static_cast<std::uint8_t>(n);
      *out++ = static_cast<std::uint8_t>(n >> 8);
      *out++ = static_cast<std::uint8_t>(~n);
      *out++ = static_cast<std::uint8_t>(~n >> 8);
      std::memcpy(out, raw.data() + at, n);
      out += n;
      at += n;
    }
    return out;
  }

  BitWriter w(out);
  w.put(1, 1);  // BFINAL
  w.put(2, 2);  // BTYPE 10: dynamic Huffman codes
  w.put(static_cast<std::uint32_t>(kLitLen - 257), 5);
  w.put(2 - 1, 5);
  w.put(static_cast<std::uint32_t>(hclen - 4), 4);
  for (std::size_t i = 0; i < hclen; ++i) w.put(cl_len[kCodeLengthOrder[i]], 3);
  for (const std::uint8_t l : all_lengths) w.code(cl_code[l]);
  for (const std::uint8_t b : raw) w.code(lit_code[b]);
  w.code(lit_code[256]);
  return w.flush();
}

// Appends a chunk's CRC over its type and data: the 4 + `length` bytes at `type`.
void putCrc(std::vector<std::uint8_t>& png, std::size_t type, std::size_t length) {
  const uLong crc = ::crc32(::crc32(0L, Z_NULL, 0), png.data() + type, static_cast<uInt>(4 + length));
  const std::size_t at = png.size();
  png.resize(at + 4);
  putU32(png.data() + at, static_cast<std::uint32_t>(crc));
}

}  // namespace

std::vector<std::uint8_t> encodeGrayPng(const cv::Mat& gray, PngFilter filter) {
  if (gray.type() != CV_8UC1 || gray.empty())
    throw std::invalid_argument("encodeGrayPng: expected an 8-bit grey image");
  const int w = gray.cols;
  const int h = gray.rows;
  const std::size_t stride = static_cast<std::size_t>(w) + 1;  // filter-type byte + pixels
  const std::size_t raw_size = stride * static_cast<std::size_t>(h);
  if (raw_size > (std::size_t{1} << 30)) throw std::invalid_argument("encodeGrayPng: image too large");

  std::vector<std::uint8_t> raw(raw_size);
  const std::vector<std::uint8_t> zeros(static_cast<std::size_t>(w), 0);
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = raw.data() + stride * static_cast<std::size_t>(y);
    row[0] = static_cast<std::uint8_t>(filter);
    filterRow(filter, gray.ptr<std::uint8_t>(y), y > 0 ? gray.ptr<std::uint8_t>(y - 1) : zeros.data(), row + 1, w);
  }

  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const std::size_t bound = raw_size + 5 * (raw_size / 65535 + 1) + 300;
  std::vector<std::uint8_t> png(8 + 25 + 8 + 2 + bound + 4 + 4 + 12);
  std::memcpy(png.data(), kSignature, 8);
  // IHDR: width, height, bit depth 8, colour type 0 (grey), compression, filter method and
  // interlace 0.
  putU32(png.data() + 8, 13);
  std::memcpy(png.data() + 12, "IHDR", 4);
  putU32(png.data() + 16, static_cast<std::uint32_t>(w));
  putU32(png.data() + 20, static_cast<std::uint32_t>(h));
  const std::uint8_t ihdr_tail[5] = {8, 0, 0, 0, 0};
  std::memcpy(png.data() + 24, ihdr_tail, 5);
  png.resize(29);
  putCrc(png, 12, 13);

  // IDAT: one zlib stream (RFC 1950: CMF 0x78 = deflate with a 32 KiB window, FLG 0x01 so
  // that CMF * 256 + FLG is a multiple of 31), the deflate data, the Adler-32 of the rows.
  const std::size_t idat = png.size();
  png.resize(idat + 8 + 2 + bound + 4);
  std::memcpy(png.data() + idat + 4, "IDAT", 4);
  png[idat + 8] = 0x78;
  png[idat + 9] = 0x01;
  std::uint8_t* end = deflateLiterals(raw, png.data() + idat + 10);
  const uLong adler = ::adler32(::adler32(0L, Z_NULL, 0), raw.data(), static_cast<uInt>(raw_size));
  putU32(end, static_cast<std::uint32_t>(adler));
  end += 4;
  const std::size_t data = static_cast<std::size_t>(end - (png.data() + idat + 8));
  png.resize(idat + 8 + data);
  putU32(png.data() + idat, static_cast<std::uint32_t>(data));
  putCrc(png, idat + 4, data);

  // IEND.
  const std::size_t iend = png.size();
  png.resize(iend + 8);
  putU32(png.data() + iend, 0);
  std::memcpy(png.data() + iend + 4, "IEND", 4);
  putCrc(png, iend + 4, 0);
  return png;
}

}  // namespace linenav::camera
