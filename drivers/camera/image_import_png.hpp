// SPDX-License-Identifier: MIT
// A fast encoder for the frames an import stores: 8-bit grey, lossless PNG (IHDR colour
// type 0, bit depth 8, no interlace, one IDAT chunk holding a zlib stream of one dynamic
// Huffman deflate block), readable by every PNG reader and by RecordingReader (cv::imdecode)
// like encodeFrame()'s output.
//
// Why not cv::imencode: through libpng and zlib a 640x480 frame costs about 6 ms (libpng
// tries the five row filters on every row, zlib looks for matches); on camera frames the
// matches are almost worthless once rows are filtered (zlib's Huffman-only strategy gives
// files as small as its run-length one), so one fixed filter and Huffman codes for the
// filtered bytes, written here, give files of the same size in a fraction of the time
// (bench_import, BM_ColourStages). An import of colour frames is bound by decoding the
// source and by this encoding.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace linenav::camera {

// The PNG row filter applied to every row (PNG specification, section 9.2).
enum class PngFilter : std::uint8_t { none = 0, sub = 1, up = 2, average = 3, paeth = 4 };

// `gray` must be CV_8UC1 and not empty (it may be a region of a larger image); throws
// std::invalid_argument otherwise.
[[nodiscard]] std::vector<std::uint8_t> encodeGrayPng(const cv::Mat& gray, PngFilter filter = PngFilter::up);

}  // namespace linenav::camera
