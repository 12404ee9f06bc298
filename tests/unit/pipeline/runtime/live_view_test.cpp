// SPDX-License-Identifier: MIT
// The live view's parts on their own: the triple buffer the match stage writes (no torn
// frame for the reader, no wait for the writer), the HTTP server against viewers that stop
// reading, too many viewers and bad requests, the overlay's colours, the key images' pixels
// read from a map directory beside the frame (and segments only from a map without images),
// the view config.
#include "linenav/pipeline/runtime/live_view.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/core/triple_buffer.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/runtime/view_client.hpp"
#include "linenav/pipeline/runtime/view_server.hpp"
#include "linenav/tests/support/random_features.hpp"

namespace linenav::pipeline {
namespace {

using namespace std::chrono_literals;

// A frame-sized value whose every word says which publish wrote it.
struct Stamped {
  std::vector<std::uint64_t> words = std::vector<std::uint64_t>(4096, 0);
};

TEST(TripleBuffer, AReaderNeverSeesATornValueAndValuesOnlyMoveForward) {
  core::TripleBuffer<Stamped> buffer;
  constexpr std::uint64_t kWrites = 20000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kWrites; ++i) {
      Stamped& b = buffer.back();
      for (std::uint64_t& w : b.words) w = i;
      buffer.publish();
    }
    done.store(true);
  });
  std::uint64_t last = 0;
  std::uint64_t taken = 0;
  std::uint64_t torn = 0;
  while (!done.load() || buffer.taken() < buffer.published()) {
    const Stamped* s = buffer.take();
    if (s == nullptr) {
      if (done.load()) break;
      continue;
    }
    ++taken;
    const std::uint64_t v = s->words.front();
    for (const std::uint64_t w : s->words) torn += w != v ? 1 : 0;
    EXPECT_GT(v, last) << "a value older than one already taken";
    last = v;
  }
  writer.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_GT(taken, 0U);
  // The newest value is always the last one the reader can get.
  if (const Stamped* s = buffer.take()) last = s->words.front();
  EXPECT_EQ(last, kWrites);
}

TEST(TripleBuffer, TheWriterGoesOnWhileTheReaderHoldsItsValue) {
  core::TripleBuffer<Stamped> buffer;
  Stamped& first = buffer.back();
  for (std::uint64_t& w : first.words) w = 7;
  buffer.publish();
  const Stamped* held = buffer.take();
  ASSERT_NE(held, nullptr);
  // The reader keeps its value and never takes again: every publish still completes (a writer
  // that waited for the reader would hang here) and the held value does not change.
  for (std::uint64_t i = 0; i < 10000; ++i) {
    for (std::uint64_t& w : buffer.back().words) w = 100 + i;
    buffer.publish();
  }
  for (const std::uint64_t w : held->words) ASSERT_EQ(w, 7U);
  EXPECT_EQ(buffer.published(), 10001U);
  const Stamped* newest = buffer.take();
  ASSERT_NE(newest, nullptr);
  EXPECT_EQ(newest->words.front(), 100U + 9999U);
  EXPECT_EQ(buffer.take(), nullptr);  // nothing newer
}

// --- the server ---------------------------------------------------------------------------

int connectLoopback(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Everything the server sends until it closes (or `wait` passes).
std::string readUntilClosed(int fd, std::chrono::milliseconds wait = 3000ms) {
  std::string out;
  const auto until = std::chrono::steady_clock::now() + wait;
  char buf[4096];
  while (std::chrono::steady_clock::now() < until) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) != 1) continue;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return out;
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out + "<still open>";
}

std::shared_ptr<const std::string> fakeFrame(std::size_t size, char fill) {
  return std::make_shared<const std::string>(size, fill);
}

template <typename F>
bool waitFor(F done, std::chrono::milliseconds wait = 3000ms) {
  const auto until = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return done();
}

TEST(ViewServer, StreamsEveryViewerTheNewestFrameAndServesOneFrame) {
  ViewServer server(ViewServerOptions{});
  const HttpUrl stream{"127.0.0.1", server.port(), "/stream.mjpg"};
  MjpegReader a(stream, 2.0);
  MjpegReader b(stream, 2.0);
  ASSERT_TRUE(waitFor([&] { return server.viewers() == 2; }));
  server.publish(fakeFrame(1000, 'x'));
  EXPECT_EQ(a.next(), std::string(1000, 'x'));
  EXPECT_EQ(b.next(), std::string(1000, 'x'));
  server.publish(fakeFrame(70000, 'y'));
  EXPECT_EQ(a.next(), std::string(70000, 'y'));
  EXPECT_EQ(b.next(), std::string(70000, 'y'));
  EXPECT_EQ(httpGet({"127.0.0.1", server.port(), "/frame.jpg"}, 2.0), std::string(70000, 'y'));
  const std::string page = httpGet({"127.0.0.1", server.port(), "/"}, 2.0);
  EXPECT_NE(page.find("/stream.mjpg"), std::string::npos);
}

TEST(ViewServer, AViewerThatStopsReadingIsDroppedAndStallsNoOne) {
  ViewServerOptions o;
  o.client_timeout_s = 0.3;
  ViewServer server(o);
  // A viewer that asks for the stream and never reads a byte.
  const int stuck = connectLoopback(server.port());
  ASSERT_GE(stuck, 0);
  const int small = 4096;
  (void)::setsockopt(stuck, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  const std::string req = "GET /stream.mjpg HTTP/1.0\r\n\r\n";
  ASSERT_EQ(::send(stuck, req.data(), req.size(), 0), static_cast<ssize_t>(req.size()));
  MjpegReader good({"127.0.0.1", server.port(), "/stream.mjpg"}, 2.0);
  ASSERT_TRUE(waitFor([&] { return server.viewers() == 2; }));
  // Frames far larger than the socket buffers: the stuck viewer cannot take one whole.
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    char c = 'a';
    while (!stop.load()) {
      server.publish(fakeFrame(4 << 20, c));
      c = c == 'z' ? 'a' : static_cast<char>(c + 1);
      std::this_thread::sleep_for(20ms);
    }
  });
  int got = 0;
  std::string failure;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    while (std::chrono::steady_clock::now() - t0 < 1500ms) {
      const std::string f = good.next();  // throws after 2 s without a frame: a stalled server
      EXPECT_EQ(f.size(), 4U << 20);
      ++got;
    }
  } catch (const std::exception& e) {
    failure = e.what();
  }
  stop.store(true);
  publisher.join();
  EXPECT_EQ(failure, "");
  const ViewServerStats s = server.stats();
  EXPECT_EQ(s.slow_closed, 1U);
  EXPECT_GT(s.frames_dropped, 0U);  // counted, never queued
  EXPECT_GE(got, 5);                // the reading viewer kept getting frames meanwhile
  EXPECT_EQ(server.viewers(), 1);
  std::printf("[view] good viewer: %d frames of 4 MiB in 1.5 s; dropped %llu; slow closed %llu\n", got,
              static_cast<unsigned long long>(s.frames_dropped), static_cast<unsigned long long>(s.slow_closed));
  ::close(stuck);
}

TEST(ViewServer, ViewersOverTheCapAreAnswered503AndClosed) {
  ViewServerOptions o;
  o.max_clients = 2;
  ViewServer server(o);
  const int a = connectLoopback(server.port());
  const int b = connectLoopback(server.port());
  ASSERT_TRUE(waitFor([&] { return server.stats().clients == 2; }));
  const int c = connectLoopback(server.port());
  ASSERT_GE(c, 0);
  const std::string reply = readUntilClosed(c);
  EXPECT_EQ(reply.rfind("HTTP/1.0 503", 0), 0U) << reply;
  EXPECT_EQ(server.stats().rejected, 1U);
  EXPECT_EQ(server.stats().clients, 2);
  for (const int fd : {a, b, c}) ::close(fd);
  // Once they have gone there is room again.
  ASSERT_TRUE(waitFor([&] { return server.stats().clients == 0; }));
  server.publish(fakeFrame(10, 'q'));
  EXPECT_EQ(httpGet({"127.0.0.1", server.port(), "/frame.jpg"}, 2.0), std::string(10, 'q'));
}

TEST(ViewServer, BadRequestsAreAnsweredAndClosed) {
  ViewServerOptions o;
  o.request_timeout_s = 0.3;
  o.max_request = 1024;
  ViewServer server(o);
  struct Case {
    std::string request;
    std::string status;
  };
  const std::vector<Case> cases = {
      {"POST /stream.mjpg HTTP/1.0\r\n\r\n", "405"},
      {"garbage\r\n\r\n", "400"},
      {"GET /nothing-here HTTP/1.0\r\n\r\n", "404"},
      {"GET /stream.mjpg HTTP/1.0\r\nX: " + std::string(2000, 'a'), "431"},
      {"GET /stream.mjpg HTTP/1.0\r\n", "408"},                      // never finished
      {std::string("\x16\x03\x01\x02\x00\x01\r\n\r\n", 10), "400"},  // a TLS hello, say
  };
  for (const Case& c : cases) {
    const int fd = connectLoopback(server.port());
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::send(fd, c.request.data(), c.request.size(), MSG_NOSIGNAL), static_cast<ssize_t>(c.request.size()));
    const std::string reply = readUntilClosed(fd);
    EXPECT_EQ(reply.rfind("HTTP/1.0 " + c.status, 0), 0U) << "request " << c.request.substr(0, 40) << ": " << reply;
    EXPECT_EQ(reply.find("<still open>"), std::string::npos) << "not closed after " << c.status;
    ::close(fd);
  }
  EXPECT_EQ(server.stats().bad_requests, cases.size());
  // HEAD: headers only.
  const int fd = connectLoopback(server.port());
  const std::string head = "HEAD /stream.mjpg HTTP/1.0\r\n\r\n";
  ASSERT_EQ(::send(fd, head.data(), head.size(), 0), static_cast<ssize_t>(head.size()));
  const std::string reply = readUntilClosed(fd);
  EXPECT_NE(reply.find("multipart/x-mixed-replace; boundary="), std::string::npos) << reply;
  ::close(fd);
  EXPECT_EQ(server.viewers(), 0);
}

TEST(ViewServer, ABusyPortIsRefusedNamingIt) {
  ViewServer first(ViewServerOptions{});
  ViewServerOptions o;
  o.port = first.port();
  try {
    ViewServer second(o);
    FAIL() << "bound a port in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first.port())), std::string::npos) << e.what();
  }
}

// --- the overlay --------------------------------------------------------------------------

ViewFrame syntheticFrame() {
  ViewFrame f = ViewFrame::preallocated(640, 480);
  f.image.setTo(cv::Scalar(128));
  f.has_image = true;
  f.segments = {{100, 100, 300, 100},   // 0: matched with I_N only
                {100, 200, 300, 200},   // 1: with I_NN only
                {100, 300, 300, 300},   // 2: with both
                {100, 400, 300, 400}};  // 3: unmatched
  f.key_N = {{50, 50, 250, 50}, {60, 300, 260, 300}};
  f.key_NN = {{80, 120, 280, 120}, {70, 330, 270, 330}};
  f.matched_N = {{0, 0}, {2, 1}};
  f.matched_NN = {{1, 0}, {2, 1}};
  f.triplets = {{2, 1, 1}};
  f.I_P = 3;
  f.I_N = 4;
  f.I_NN = 5;
  f.key_images = 9;
  f.state = NavState::navigating;
  f.phase = NavPhase::following;
  return f;
}

// The colour at (x, y) of a BGR image, as "is it mostly this channel mix".
bool near(const cv::Mat& img, int x, int y, cv::Vec3b want) {
  for (int dy = -1; dy <= 1; ++dy) {
    const cv::Vec3b got = img.at<cv::Vec3b>(y + dy, x);
    if (std::abs(got[0] - want[0]) + std::abs(got[1] - want[1]) + std::abs(got[2] - want[2]) < 60) return true;
  }
  return false;
}

TEST(LiveViewOverlay, DrawsEachLineInTheColourOfWhatItMatched) {
  const ViewFrame f = syntheticFrame();
  const cv::Mat img = drawView(f);
  ASSERT_EQ(img.cols, 960);
  ASSERT_EQ(img.rows, 480);
  EXPECT_TRUE(near(img, 200, 100, {60, 220, 60}));   // I_N: green
  EXPECT_TRUE(near(img, 200, 200, {255, 150, 40}));  // I_NN: blue
  EXPECT_TRUE(near(img, 150, 300, {255, 60, 255}));  // both: magenta
  EXPECT_TRUE(near(img, 200, 400, {0, 140, 255}));   // unmatched: orange
  EXPECT_TRUE(near(img, 20, 250, {128, 128, 128}));  // the camera image under it
  // I_N's panel (right, top, half scale): its matched segment 1 at y = 150 green.
  EXPECT_TRUE(near(img, 640 + 40, 150, {60, 220, 60}));
  // I_NN's panel (right, bottom): its segment 0 at y = 240 + 60 blue.
  EXPECT_TRUE(near(img, 640 + 90, 240 + 60, {255, 150, 40}));
  // Encoded and decoded, it is still the same picture.
  const std::string jpeg = encodeJpeg(img, 80);
  const cv::Mat back = cv::imdecode(cv::Mat(1, static_cast<int>(jpeg.size()), CV_8UC1, const_cast<char*>(jpeg.data())),
                                    cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_TRUE(near(back, 200, 100, {60, 220, 60}));
}

TEST(LiveViewOverlay, IndicesOutsideTheListsAreIgnored) {
  ViewFrame f = syntheticFrame();
  f.matched_N.push_back({99, 99});
  f.matched_NN.push_back({-5, 1000});
  f.triplets.push_back({500, -1, 7});
  const cv::Mat img = drawView(f);  // no crash, no out-of-range write
  EXPECT_EQ(img.cols, 960);
}

// --- the key images' pixels --------------------------------------------------------------

// A map of three key images, each with a picture of its own (a gradient and a block whose
// place says which key image it is), saved with or without the images.
class KeyImageMap {
 public:
  explicit KeyImageMap(bool images)
      : dir_(std::filesystem::temp_directory_path() /
             ("linenav-view-keys-" + std::to_string(::getpid()) + (images ? "-images" : "-none"))) {
    std::filesystem::remove_all(dir_);
    core::Intrinsics K;
    K.fx = K.fy = 500.0;
    K.cx = 319.5;
    K.cy = 239.5;
    map::Map m(K, map::MapParams{});
    std::mt19937 rng(11);
    for (int i = 0; i < 3; ++i) {
      map::KeyImage k;
      k.frame = 10 * i;
      k.features = test::randomFeatures(rng, K, 6 + i);
      k.image = picture(i);
      m.appendKeyImage(std::move(k));
    }
    map::saveMap(m, dir_, map::SaveOptions{images});
  }
  ~KeyImageMap() { std::filesystem::remove_all(dir_); }
  KeyImageMap(const KeyImageMap&) = delete;
  KeyImageMap& operator=(const KeyImageMap&) = delete;
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

  static cv::Mat picture(int i) {
    cv::Mat img(480, 640, CV_8UC1);
    for (int y = 0; y < img.rows; ++y) {
      for (int x = 0; x < img.cols; ++x) img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x / 3 + y / 5) % 200);
    }
    cv::rectangle(img, cv::Rect(100 + 150 * i, 200, 120, 160), cv::Scalar(250), cv::FILLED);
    return img;
  }

 private:
  std::filesystem::path dir_;
};

TEST(LiveViewKeyImages, TheKeyImagePanelShowsTheKeyImagesPixelsFromTheMap) {
  const KeyImageMap m(true);
  KeyImageCache cache(2);
  cache.setMap(m.dir());
  ViewFrame f = syntheticFrame();
  f.I_N = 1;
  f.I_NN = 2;
  f.frame_N = 10;
  f.segments_N = 7;
  f.frame_NN = 20;
  f.segments_NN = 8;
  f.key_N.clear();  // no segments over the pixels: the panels are the images alone
  f.key_NN.clear();
  f.matched_N.clear();
  f.matched_NN.clear();
  f.triplets.clear();
  ViewKeyImages keys;
  keys.N = cache.get(f.I_N, f.frame_N, f.segments_N);
  keys.NN = cache.get(f.I_NN, f.frame_NN, f.segments_NN);
  ASSERT_NE(keys.N, nullptr) << cache.note();
  ASSERT_NE(keys.NN, nullptr) << cache.note();
  EXPECT_EQ(cache.loads(), 2U);
  ASSERT_EQ(keys.N->type(), CV_8UC1);
  ASSERT_EQ(keys.N->size(), cv::Size(640, 480));
  EXPECT_EQ(cv::norm(*keys.N, KeyImageMap::picture(1), cv::NORM_INF), 0.0);
  const cv::Mat img = drawView(f, keys);
  // I_N's panel is x 640..959, y 0..239: key image 1 at half scale. Compare a region below
  // the text band (y < 44 across the whole view) and above the title, in grey.
  const cv::Rect region(10, 50, 300, 160);
  cv::Mat expected;
  cv::resize(KeyImageMap::picture(1), expected, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  cv::Mat panel;
  cv::cvtColor(img(cv::Rect(640, 0, 320, 240))(region), panel, cv::COLOR_BGR2GRAY);
  EXPECT_LE(cv::norm(panel, expected(region), cv::NORM_INF), 1.0);
  // And I_NN's panel (y 240..479) is key image 2, not key image 1.
  cv::resize(KeyImageMap::picture(2), expected, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  cv::cvtColor(img(cv::Rect(640, 240, 320, 240))(region), panel, cv::COLOR_BGR2GRAY);
  EXPECT_LE(cv::norm(panel, expected(region), cv::NORM_INF), 1.0);
  cv::resize(KeyImageMap::picture(1), expected, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  EXPECT_GT(cv::norm(panel, expected(region), cv::NORM_INF), 100.0);
  // Asked again, the images come from the cache.
  (void)cache.get(1, 10, 7);
  (void)cache.get(2, 20, 8);
  EXPECT_EQ(cache.loads(), 2U);
  // A key image that is not the navigator's (another teach frame) is not shown as if it were.
  KeyImageCache other;
  other.setMap(m.dir());
  EXPECT_EQ(other.get(1, 11, 7), nullptr);
  EXPECT_NE(other.note().find("another key image"), std::string::npos) << other.note();
}

TEST(LiveViewKeyImages, AMapWithoutImagesShowsSegmentsAndSaysSo) {
  const KeyImageMap m(false);
  KeyImageCache cache;
  cache.setMap(m.dir());
  ViewFrame f = syntheticFrame();
  f.frame_N = 10;
  f.segments_N = 7;
  ViewKeyImages keys;
  keys.N = cache.get(1, 10, 7);
  EXPECT_EQ(keys.N, nullptr);
  EXPECT_NE(cache.note().find("stores no images"), std::string::npos) << cache.note();
  keys.note = cache.note();
  const cv::Mat img = drawView(f, keys);
  EXPECT_TRUE(near(img, 640 + 40, 150, {60, 220, 60}));  // I_N's matched segment, as before
  // The panel's background stays the plain dark grey.
  EXPECT_TRUE(near(img, 640 + 300, 100, {30, 30, 30}));
}

TEST(LiveViewKeyImages, ACorruptKeyImageIsRefusedWithTheStoresCheck) {
  const KeyImageMap m(true);
  const std::filesystem::path png = m.dir() / "keys" / "000001.png";
  ASSERT_TRUE(std::filesystem::exists(png));
  {
    std::fstream io(png, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(100);
    io.put('\x5a');
  }
  EXPECT_THROW((void)map::readKeyImage(m.dir(), 1), map::MapError);
  KeyImageCache cache;
  cache.setMap(m.dir());
  EXPECT_EQ(cache.get(1, 10, 7), nullptr);
  EXPECT_NE(cache.note().find("checksum"), std::string::npos) << cache.note();
  // The others are still shown.
  EXPECT_NE(cache.get(0, 0, 6), nullptr) << cache.note();
}

// --- config --------------------------------------------------------------------------------

TEST(ViewConfig, ShippedAndEmptyAreTheDefaultsAndBadValuesNameTheKey) {
  const auto same = [](const core::ViewConfig& a, const core::ViewConfig& b) {
    return a.enabled == b.enabled && a.bind == b.bind && a.port == b.port && a.max_fps == b.max_fps &&
           a.max_clients == b.max_clients && a.jpeg_quality == b.jpeg_quality &&
           a.client_timeout_s == b.client_timeout_s;
  };
  EXPECT_TRUE(same(core::loadConfig("conf/linenavd.yaml").view, core::ViewConfig{}));
  EXPECT_TRUE(same(core::parseConfig("", "empty.yaml").view, core::ViewConfig{}));
  EXPECT_FALSE(core::ViewConfig{}.enabled);
  EXPECT_EQ(core::ViewConfig{}.bind, "127.0.0.1");
  for (const std::string bad : {"view: {bind: localhost}", "view: {bind: 300.1.1.1}", "view: {port: 70000}",
                                "view: {max_fps: 0}", "view: {jpeg_quality: 101}", "view: {colour: red}"}) {
    try {
      (void)core::parseConfig(bad, "bad.yaml");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("view"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace linenav::pipeline
