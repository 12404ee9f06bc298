// SPDX-License-Identifier: MIT
// The live view end to end: linenavd's Daemon on the bench (simulated Pioneer behind the real
// ARCOS driver, the simulated camera in the room at 30 fps) repeating the room's map with
// view.enabled; a viewer on the MJPEG stream receives JPEGs that decode, first the
// placeholder (nothing running), then frames with the overlay: coloured segments over the
// camera picture, the lines matched to I_N (green) once navigating. `linenavctl view --out`
// saves frames that decode too. Prints the frame rate the viewer got (a figure, not a bound).
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "../daemon/bench.hpp"
#include "linenav/pipeline/runtime/view_client.hpp"

namespace linenav::bench {
namespace {

using namespace std::chrono_literals;

cv::Mat decode(const std::string& jpeg) {
  return cv::imdecode(cv::Mat(1, static_cast<int>(jpeg.size()), CV_8UC1, const_cast<char*>(jpeg.data())),
                      cv::IMREAD_COLOR);
}

struct Colours {
  int coloured = 0;  // any strongly coloured pixel: the overlay (the camera is grey, the text white)
  int green = 0;     // matched with I_N
  int magenta = 0;   // matched with I_N and I_NN
};
Colours countColours(const cv::Mat& bgr, int width) {
  Colours c;
  for (int y = 44; y < bgr.rows; ++y) {  // below the text band
    for (int x = 0; x < width; ++x) {    // the camera frame only, not the key panels
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const int b = p[0], g = p[1], r = p[2];
      if (std::max({b, g, r}) - std::min({b, g, r}) > 80) ++c.coloured;
      if (g > r + 60 && g > b + 60) ++c.green;
      if (b > g + 80 && r > g + 80) ++c.magenta;
    }
  }
  return c;
}

TEST(LiveViewOnTheBench, ARepeatIsServedAsDecodableFramesWithTheOverlay) {
  BenchOptions o;
  o.lost_after_frames = 10;
  o.extra_yaml = "view: {enabled: true, port: 0, max_fps: 10}\n";
  Bench bench("view", o);
  const pipeline::LiveView* view = bench.daemon->liveView();
  ASSERT_NE(view, nullptr);
  const int width = bench.camera->intrinsics().width;
  const int height = bench.camera->intrinsics().height;

  pipeline::MjpegReader reader(pipeline::parseHttpUrl(view->url() + "stream.mjpg"), 5.0);
  // Nothing runs yet: the placeholder, the size of the view.
  const cv::Mat idle = decode(reader.next());
  ASSERT_FALSE(idle.empty());
  EXPECT_EQ(idle.cols, width * 3 / 2);
  EXPECT_EQ(idle.rows, height);

  bench.daemon->startRepeat(taughtMap("room").dir);
  const core::Timestamp t0 = core::now();
  int frames = 0;
  int with_overlay = 0;
  int with_matches = 0;
  Colours best;
  core::Timestamp first_overlay{};
  while (core::now() - t0 < 6s) {
    const cv::Mat f = decode(reader.next());
    ASSERT_FALSE(f.empty()) << "a frame that does not decode";
    ASSERT_EQ(f.cols, width * 3 / 2);
    ++frames;
    const Colours c = countColours(f, width);
    if (c.coloured > 500) {
      if (with_overlay++ == 0) first_overlay = core::now();
    }
    if (c.green > 100 || c.magenta > 100) ++with_matches;
    if (c.green + c.magenta > best.green + best.magenta) best = c;
    if (with_matches >= 10) break;
  }
  const double s = core::toSeconds(core::now() - first_overlay);
  const nlohmann::json reply = pipeline::requestOnce(bench.config.status.socket, {{"cmd", "status"}});
  ASSERT_TRUE(reply.contains("status")) << reply.dump();
  const nlohmann::json& status = reply["status"];
  const pipeline::LiveViewStats vs = view->stats();
  std::printf(
      "[view] %d frames, %d with the overlay, %d with matched lines; %.1f frames/s after the first overlay; "
      "best frame %d coloured / %d green / %d magenta px; drawn %llu, dropped %llu, draw max %.1f ms, jpeg %zu B; "
      "state %s, I_N %d\n",
      frames, with_overlay, with_matches, s > 0.0 ? (with_overlay - 1) / s : 0.0, best.coloured, best.green,
      best.magenta, static_cast<unsigned long long>(vs.frames_drawn),
      static_cast<unsigned long long>(vs.server.frames_dropped), vs.draw_ms_max, vs.jpeg_bytes_last,
      status.value("nav_state", std::string("?")).c_str(), status.value("key_N", -1));
  EXPECT_GE(with_overlay, 10);
  EXPECT_GE(with_matches, 10) << "no frame showed lines matched to I_N";
  EXPECT_GT(vs.frames_published, 0U);

  // linenavctl: the URL, then frames saved into a directory.
  const fs::path out = bench.dir / "frames";
  const std::string ctl = std::string(LINENAVCTL) + " -s " + bench.config.status.socket;
  const std::string saved = (bench.dir / "saved.txt").string();
  ASSERT_EQ(std::system((ctl + " view --out " + out.string() + " --frames 3 > " + saved).c_str()), 0);
  for (int i = 1; i <= 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.jpg", i);
    const cv::Mat f = cv::imread((out / name).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(f.empty()) << (out / name);
    EXPECT_EQ(f.cols, width * 3 / 2);
    EXPECT_GT(countColours(f, width).coloured, 500) << name;
  }
  const std::string listed = (bench.dir / "url.txt").string();
  ASSERT_EQ(std::system((ctl + " view --json > " + listed).c_str()), 0);
  std::ifstream in(listed);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.value("stream", std::string()), view->url() + "stream.mjpg");
  EXPECT_GE(j.value("frames_sent", 0), 3);
  bench.daemon->idle();
}

TEST(LiveViewOnTheBench, OffByDefaultAndSaysSo) {
  Bench bench("view-off");
  EXPECT_EQ(bench.daemon->liveView(), nullptr);
  EXPECT_EQ(bench.statusJson().value("mode", std::string()), "idle");
  bench.daemon->startRepeat(taughtMap("room").dir);
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(bench.statusJson().value("mode", std::string()), "repeat");
  bench.daemon->idle();
  const nlohmann::json reply = pipeline::requestOnce(bench.config.status.socket, {{"cmd", "view"}});
  EXPECT_FALSE(reply.value("ok", true));
  EXPECT_NE(reply.value("error", std::string()).find("view.enabled"), std::string::npos) << reply.dump();
}

}  // namespace
}  // namespace linenav::bench
