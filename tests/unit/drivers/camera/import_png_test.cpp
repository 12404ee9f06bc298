// SPDX-License-Identifier: MIT
// The import's grey PNG encoder (image_import_png.hpp): every filter decodes back to the
// same pixels through OpenCV's reader (libpng, which checks every CRC and the Adler-32), on
// camera-like frames, noise (stored blocks), a constant image, tiny and odd sizes, a region
// of a larger image, and byte counts skewed enough that the optimal Huffman code is deeper
// than deflate's 15 bits.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "linenav/drivers/camera/image_import_png.hpp"

namespace linenav::camera {
namespace {

constexpr PngFilter kFilters[] = {PngFilter::none, PngFilter::sub, PngFilter::up, PngFilter::average, PngFilter::paeth};

// Decodes `png` and expects exactly `gray` back, as an 8-bit one-channel image.
void expectRoundTrip(const cv::Mat& gray, const std::string& what) {
  for (const PngFilter f : kFilters) {
    SCOPED_TRACE(what + ", filter " + std::to_string(static_cast<int>(f)));
    const std::vector<std::uint8_t> png = encodeGrayPng(gray, f);
    const cv::Mat back = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(back.empty());
    ASSERT_EQ(back.type(), CV_8UC1);
    ASSERT_EQ(back.size(), gray.size());
    EXPECT_EQ(cv::norm(back, gray, cv::NORM_INF), 0.0);
  }
}

// Smooth shading, edges and mild sensor noise, like a camera frame.
cv::Mat cameraLike(cv::Size size, int seed) {
  cv::Mat img(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(40 + (x + 2 * y) % 150);
  }
  cv::rectangle(img, {size.width / 4, size.height / 3}, {size.width / 2, size.height / 2}, cv::Scalar(230), -1);
  cv::line(img, {0, size.height - 1}, {size.width - 1, 0}, cv::Scalar(10), 3);
  cv::Mat noise(size, CV_8UC1);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  cv::add(img, noise, img);
  return img;
}

TEST(ImportPng, CameraLikeFramesDecodeToTheSamePixels) {
  expectRoundTrip(cameraLike({640, 480}, 1), "640x480");
  expectRoundTrip(cameraLike({161, 97}, 2), "odd size");
}

TEST(ImportPng, NoiseFallsBackToStoredBlocksAndStillDecodes) {
  cv::Mat noise(480, 640, CV_8UC1);
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  expectRoundTrip(noise, "uniform noise");
  // Stored data is never much larger than the pixels (5 bytes per 64 KiB block).
  EXPECT_LT(encodeGrayPng(noise, PngFilter::none).size(), 640U * 481U + 100U);
}

TEST(ImportPng, ConstantTinyAndRegionImagesDecode) {
  expectRoundTrip(cv::Mat(480, 640, CV_8UC1, cv::Scalar(77)), "constant");
  expectRoundTrip(cv::Mat(1, 1, CV_8UC1, cv::Scalar(200)), "1x1");
  expectRoundTrip(cv::Mat(5, 1, CV_8UC1, cv::Scalar(0)), "1 wide");
  const cv::Mat big = cameraLike({300, 200}, 4);
  const cv::Mat region = big(cv::Rect(17, 23, 101, 55));
  ASSERT_FALSE(region.isContinuous());
  expectRoundTrip(region, "region of a larger image");
}

TEST(ImportPng, SkewedCountsNeedingCodesOverFifteenBitsStayValid) {
  // Value k appears Fibonacci(k) times: the optimal Huffman code for such counts is about
  // as deep as there are values (26 here), over deflate's limit of 15 bits.
  std::vector<std::uint8_t> values;
  std::uint64_t a = 1;
  std::uint64_t b = 1;
  for (int k = 1; k <= 26; ++k) {
    values.insert(values.end(), a, static_cast<std::uint8_t>(k));
    const std::uint64_t c = a + b;
    a = b;
    b = c;
  }
  const int w = 1000;
  const int h = static_cast<int>(values.size() / w);
  cv::Mat img(h, w, CV_8UC1, values.data());
  expectRoundTrip(img.clone(), "Fibonacci counts");
}

TEST(ImportPng, RefusesWhatIsNotOneChannelEightBits) {
  EXPECT_THROW((void)encodeGrayPng(cv::Mat(4, 4, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW((void)encodeGrayPng(cv::Mat(4, 4, CV_16UC1)), std::invalid_argument);
  EXPECT_THROW((void)encodeGrayPng(cv::Mat()), std::invalid_argument);
}

}  // namespace
}  // namespace linenav::camera
