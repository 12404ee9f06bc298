// SPDX-License-Identifier: MIT
// SimCamera renders from the pose its source reports, stamps and labels every frame, and is
// what `sim:WORLD` opens.
#include "linenav/drivers/sim/camera/sim_camera.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <thread>
#include <vector>

#include "linenav/drivers/devices/simulated.hpp"

namespace linenav::sim {
namespace {

TEST(SimCamera, RendersThePoseTheSourceReportsAndLabelsIt) {
  const WorldDesc world = loadWorld(findWorld("corridor"));
  core::Pose2 pose{1.0, 0.0, 0.0};
  SimCameraOptions o;
  o.paced = false;
  SimCamera cam(world, [&] { return PoseSample{pose, {0.15, 0.0}, pose, 0.0}; }, o);
  cv::Mat a(480, 640, CV_8UC1);
  const std::uint8_t* buffer = a.data;
  const core::Timestamp before = core::now();
  const camera::GrabResult r = cam.grab(a, std::chrono::milliseconds(100));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(a.data, buffer);
  EXPECT_GE(r.capture_time, before);
  EXPECT_GE(r.receive_time, r.capture_time);
  ASSERT_TRUE(r.ground_truth);
  EXPECT_DOUBLE_EQ(r.ground_truth->x, 1.0);
  // The same pose renders the same image; another pose a different one.
  Renderer reference(buildScene(world), defaultIntrinsics());
  cv::Mat expected;
  reference.render(pose, expected);
  EXPECT_EQ(cv::norm(a, expected, cv::NORM_INF), 0.0);
  pose = {3.0, 0.2, 0.1};
  cv::Mat b;
  const camera::GrabResult r2 = cam.grab(b, std::chrono::milliseconds(100));
  EXPECT_EQ(r2.sequence, r.sequence + 1);
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1) / a.total(), 5.0);
}

// People set on the camera's source are drawn from the next frame on, in front of what they
// hide, and gone again once the source drops them (SimulatedPioneer::setPeople reaches the
// camera that follows it this way).
TEST(SimCamera, ThePeopleOfItsSourceAreSeenInFrontOfWhatTheyHide) {
  const WorldDesc world = loadWorld(findWorld("corridor"));
  const core::Pose2 pose{1.0, 0.0, 0.0};
  SimCameraOptions o;
  o.paced = false;
  SimCamera cam(
      world,
      [&] {
        return PoseSample{pose, {}, pose, 0.0};
      },
      o);
  std::uint64_t version = 0;
  std::vector<BoxDesc> people;
  int reads = 0;
  cam.setPeopleSource({[&] { return version; },
                       [&] {
                         ++reads;
                         return people;
                       }});
  Renderer reference(buildScene(world), defaultIntrinsics());
  cv::Mat empty;
  reference.render(pose, empty);
  cv::Mat img;
  ASSERT_TRUE(cam.grab(img, std::chrono::milliseconds(100)).ok());
  EXPECT_EQ(cv::norm(img, empty, cv::NORM_INF), 0.0) << "nobody there yet";
  EXPECT_EQ(reads, 0) << "read only when the version changes";

  // A person 0.5 m wide, 1.7 m tall, 1 m ahead of the camera on the optical axis.
  BoxDesc p;
  p.id = "p1";
  p.kind = "person";
  p.texture = "person";
  p.center = {1.0 + CameraMount{}.delta + 1.0 + 0.2, 0.0};
  p.size = {0.4, 0.5, 1.7};
  people = {p};
  ++version;
  ASSERT_TRUE(cam.grab(img, std::chrono::milliseconds(100)).ok());
  EXPECT_EQ(reads, 1);
  const Renderer& r = cam.view().renderer();
  const int scene_patches = static_cast<int>(r.scene().patches.size());
  // The person's front face (1 m ahead, 0.5 m wide: +-125 px at f = 500) covers the centre
  // of the image and nothing beyond their outline.
  EXPECT_GE(r.patchAt(320, 240), scene_patches) << "the person hides the corridor's end";
  EXPECT_GE(r.patchAt(320 - 100, 240), scene_patches);
  EXPECT_LT(r.patchAt(320 - 160, 240), scene_patches) << "beside them the corridor";
  const cv::Rect front(320 - 110, 240 - 100, 220, 200);
  EXPECT_GT(cv::norm(img(front), empty(front), cv::NORM_L1) / front.area(), 5.0);
  ASSERT_TRUE(cam.grab(img, std::chrono::milliseconds(100)).ok());
  EXPECT_EQ(reads, 1) << "not read again while unchanged";

  people.clear();
  ++version;
  ASSERT_TRUE(cam.grab(img, std::chrono::milliseconds(100)).ok());
  EXPECT_EQ(cv::norm(img, empty, cv::NORM_INF), 0.0) << "gone again";
}

TEST(SimCamera, PacedCameraTimesOutBeforeTheNextFrameIsDue) {
  const WorldDesc world = loadWorld(findWorld("room"));
  PoseChannel channel({{1.2, 1.2, 0.0}, {}, {}, 0.0});
  SimCameraOptions o;
  o.fps = 2.0;
  SimCamera cam(world, channel, o);
  cv::Mat img;
  const core::Timestamp schedule_start = core::now();
  const camera::GrabResult first = cam.grab(img, std::chrono::milliseconds(50));
  ASSERT_TRUE(first.ok());
  // The next frame is due 500 ms after the first call: a 20 ms wait is a Timeout.
  EXPECT_EQ(cam.grab(img, std::chrono::milliseconds(20)).status, camera::GrabResult::Status::Timeout);
  channel.publish({{2.0, 1.2, 0.0}, {}, {}, 0.5});
  const camera::GrabResult second = cam.grab(img, std::chrono::seconds(2));
  ASSERT_TRUE(second.ok());
  // Absolute schedule: never before its tick, whatever the first frame's jitter.
  EXPECT_GE(second.capture_time - schedule_start, std::chrono::milliseconds(500));
  EXPECT_DOUBLE_EQ(second.ground_truth->x, 2.0);
  EXPECT_EQ(cam.counters().timeouts, 1u);
}

TEST(SimCamera, OpenCameraSimSchemeOpensTheNamedWorld) {
  const devices::DeviceRegistry registry = devices::allDevices();
  const auto cam = devices::openCamera("sim:room", {}, registry);
  EXPECT_NE(cam->describe().find("'room'"), std::string::npos) << cam->describe();
  EXPECT_THROW((void)devices::openCamera("sim:atlantis", {}, registry), camera::CameraError);
  // The real drivers alone do not know the stand-in's scheme.
  EXPECT_THROW((void)camera::openCamera("sim:room"), camera::CameraError);
}

TEST(SimCamera, StoppedItRendersNothingAndStartedItRunsAFreshSchedule) {
  const WorldDesc world = loadWorld(findWorld("room"));
  SimCameraOptions o;
  o.fps = 2.0;  // a 500 ms period: far longer than a render
  const PoseSample s{{2.0, 0.0, 0.0}, {}, {}, 1.0};
  SimCamera cam(
      world, [&] { return s; }, o);
  cv::Mat img;
  ASSERT_TRUE(cam.grab(img, std::chrono::seconds(1)).ok());
  cam.stop();
  EXPECT_EQ(cam.grab(img, std::chrono::milliseconds(100)).status, camera::GrabResult::Status::Timeout);
  EXPECT_EQ(cam.counters().completed, 1u);
  // Started after a pause of several periods: one frame at once, the next a period later
  // (not a burst catching up), and the pause is no underrun.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  cam.start();
  ASSERT_TRUE(cam.grab(img, std::chrono::seconds(0)).ok());
  EXPECT_EQ(cam.grab(img, std::chrono::seconds(0)).status, camera::GrabResult::Status::Timeout);
  EXPECT_EQ(cam.counters().underruns, 0u);
  EXPECT_EQ(cam.counters().completed, 2u);
}

TEST(SimCamera, PerturbationsChangeTheFrameDeterministically) {
  const WorldDesc world = loadWorld(findWorld("corridor"));
  SimCameraOptions o;
  o.paced = false;
  o.perturb = parsePerturbations("noise=3,exposure=0.7,vignette=0.3", 5);
  const PoseSample s{{2.0, 0.0, 0.0}, {}, {}, 1.0};
  SimCamera a(world, [&] { return s; }, o);
  SimCamera b(world, [&] { return s; }, o);
  cv::Mat fa, fb;
  ASSERT_TRUE(a.grab(fa, {}).ok());
  ASSERT_TRUE(b.grab(fb, {}).ok());
  EXPECT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0.0) << "same seed, same frame";
  Renderer clean(buildScene(world), defaultIntrinsics());
  cv::Mat ref;
  clean.render(s.pose, ref);
  EXPECT_LT(cv::mean(fa)[0], 0.8 * cv::mean(ref)[0]) << "exposure 0.7 darkens";
}

TEST(SimCamera, ColourFramesTintSurfacesAndKeepTheGrayStructure) {
  const WorldDesc world = loadWorld(findWorld("corridor"));
  SimCameraOptions o;
  o.paced = false;
  o.colour = true;
  const core::Pose2 pose{0.0, 0.0, 0.0};
  SimCamera cam(world, [&] { return PoseSample{pose, {}, pose, 0.0}; }, o);
  EXPECT_EQ(cam.imageType(), CV_8UC3);
  cv::Mat colour;
  ASSERT_TRUE(cam.grab(colour, {}).ok());
  ASSERT_EQ(colour.type(), CV_8UC3);
  // The door 1.5 m ahead on the right (x = 1.5, y = -1) is wood: redder than it is blue.
  const auto door = cam.view().renderer().project({1.5, -0.99, 1.0}, pose);
  ASSERT_TRUE(door);
  const cv::Vec3b px = colour.at<cv::Vec3b>(static_cast<int>(door->y()), static_cast<int>(door->x()));
  EXPECT_GT(px[2], px[0] + 20) << "BGR " << int(px[0]) << " " << int(px[1]) << " " << int(px[2]);
  // Edges stay where they are in gray: the colour frame's luminance matches the gray one.
  Renderer gray(buildScene(world), defaultIntrinsics());
  cv::Mat g, lum;
  gray.render(pose, g);
  cv::cvtColor(colour, lum, cv::COLOR_BGR2GRAY);
  cv::Mat gx, lx;
  cv::Sobel(g, gx, CV_32F, 1, 0);
  cv::Sobel(lum, lx, CV_32F, 1, 0);
  EXPECT_GT(gx.dot(lx) / std::sqrt(gx.dot(gx) * lx.dot(lx)), 0.95);
}

}  // namespace
}  // namespace linenav::sim
