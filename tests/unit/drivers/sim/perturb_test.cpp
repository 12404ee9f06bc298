// SPDX-License-Identifier: MIT
// Perturbations do what they say, measured on rendered frames, and bad lists are refused.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "linenav/drivers/sim/perturb.hpp"

namespace linenav::sim {
namespace {

std::string parseError(const std::string& list) {
  try {
    (void)parsePerturbations(list);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

double gradientEnergy(const cv::Mat& img) {
  cv::Mat gx;
  cv::Sobel(img, gx, CV_32F, 1, 0);
  return cv::mean(cv::abs(gx))[0];
}

TEST(Perturbations, ParsesEveryKind) {
  const Perturbations p = parsePerturbations(
      "noise=2.5,exposure=0.6,drift=0.2,dead_light=1:3,blur=0.04,vignette=0.3,people=2,remove=table,move=pillar:0.5:-0.2,"
      "add=2,doors=toggle",
      9);
  EXPECT_EQ(p.seed, 9u);
  EXPECT_DOUBLE_EQ(p.noise_sigma, 2.5);
  EXPECT_DOUBLE_EQ(p.exposure, 0.6);
  ASSERT_EQ(p.dead_lights.size(), 2u);
  EXPECT_EQ(p.dead_lights[1], 3);
  EXPECT_DOUBLE_EQ(p.blur_s, 0.04);
  EXPECT_EQ(p.people, 2);
  ASSERT_EQ(p.move.size(), 1u);
  EXPECT_DOUBLE_EQ(p.move[0].second.y(), -0.2);
  EXPECT_EQ(p.doors, "toggle");
}

TEST(Perturbations, BadItemsAreNamed) {
  EXPECT_NE(parseError("noise=loud").find("'noise=loud'"), std::string::npos);
  EXPECT_NE(parseError("fog=1").find("'fog=1': unknown"), std::string::npos);
  EXPECT_NE(parseError("vignette=2").find("must be in"), std::string::npos);
  EXPECT_NE(parseError("move=box1:0.3").find("expected move=ID:DX:DY"), std::string::npos);
  const WorldDesc room = loadWorld(findWorld("room"));
  try {
    (void)applyWorldEdits(room, parsePerturbations("remove=sofa"));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no box 'sofa'"), std::string::npos) << e.what();
  }
}

TEST(Perturbations, FurnitureAndDoorEdits) {
  const WorldDesc room = loadWorld(findWorld("room"));
  const WorldDesc edited = applyWorldEdits(room, parsePerturbations("remove=table,move=pillar:0.5:0.25,add=3,doors=open", 4));
  int doors_open = 0, doors = 0;
  for (const WallDesc& w : edited.walls) {
    for (const WallItem& i : w.items) {
      doors += i.kind == WallItem::Kind::Door;
      doors_open += i.kind == WallItem::Kind::Door && i.open;
    }
  }
  EXPECT_EQ(doors, doors_open);
  EXPECT_GT(doors, 0);
  EXPECT_EQ(edited.boxes.size(), room.boxes.size() - 1 + 3);
  for (const BoxDesc& b : edited.boxes) {
    EXPECT_NE(b.id, "table");
    if (b.id == "pillar") {
      EXPECT_DOUBLE_EQ(b.center.x(), 5.5);
      EXPECT_DOUBLE_EQ(b.center.y(), 3.25);
    }
  }
  // Added boxes leave the taught path drivable.
  const Scene scene = buildScene(edited);
  for (double s = 0.0; s <= scene.path.length(); s += 0.1) {
    const Eigen::Vector2d p = scene.path.pointAt(s);
    EXPECT_FALSE(checkCollision(scene, {p.x(), p.y(), 0}).has_value()) << s;
  }
}

TEST(Perturbations, DeadLightPanelGoesDarkAndDimsItsSurroundings) {
  const WorldDesc corridor = loadWorld(findWorld("corridor"));
  const PoseSample s{{0.5, 0.0, 0.0}, {}, {}, 0.0};
  PerturbedView normal(corridor, {});
  PerturbedView dead(corridor, parsePerturbations("dead_light=2"));
  cv::Mat a, b;
  normal.render(s, a);
  dead.render(s, b);
  // Light 2 is the panel at x = 6.5 m; find where it appears in the normal frame.
  const Patch& panel = normal.scene().patches[static_cast<std::size_t>(normal.scene().light_patches[2])];
  const auto c = normal.renderer().project(panel.point(panel.width / 2, panel.height / 2), s.pose);
  ASSERT_TRUE(c);
  const cv::Rect r(static_cast<int>(c->x()) - 3, static_cast<int>(c->y()) - 1, 6, 3);
  EXPECT_GT(cv::mean(a(r))[0], 200.0);
  EXPECT_LT(cv::mean(b(r))[0], 0.5 * cv::mean(a(r))[0]);
  EXPECT_LT(cv::mean(b)[0], cv::mean(a)[0] - 2.0) << "the surroundings dim too";
}

TEST(Perturbations, MotionBlurSoftensEdgesAndNoiseHasTheRequestedSigma) {
  const WorldDesc corridor = loadWorld(findWorld("corridor"));
  const PoseSample turning{{2.0, 0.0, 0.0}, {0.15, 0.6}, {}, 0.0};
  PerturbedView sharp(corridor, {});
  PerturbedView blurred(corridor, parsePerturbations("blur=0.1"));
  cv::Mat a, b;
  sharp.render(turning, a);
  blurred.render(turning, b);
  EXPECT_LT(gradientEnergy(b), 0.85 * gradientEnergy(a));

  PerturbedView noisy(corridor, parsePerturbations("noise=4", 3));
  cv::Mat n;
  noisy.render(turning, n);
  cv::Mat diff;
  cv::subtract(n, a, diff, cv::noArray(), CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  EXPECT_NEAR(sd[0], 4.0, 0.4);  // quantisation and clipping add a little
  EXPECT_NEAR(mean[0], 0.0, 0.3);
}

TEST(Perturbations, PeopleWalkAcrossThePath) {
  const WorldDesc room = loadWorld(findWorld("room"));
  PerturbedView view(room, parsePerturbations("people=1", 2));
  const auto p0 = view.people(0.0);
  const auto p1 = view.people(1.0);
  ASSERT_EQ(p0.size(), 1u);
  const double moved = (p1[0].center - p0[0].center).norm();
  EXPECT_GT(moved, 0.05);
  EXPECT_LT(moved, 0.75) << "walking pace";
  // Seen from a metre before where the person crosses, the person is in the picture.
  const Path& path = view.scene().path;
  const auto at = path.project(p0[0].center);
  const Eigen::Vector2d from = path.pointAt(at.along - 1.5);
  const core::Pose2 pose{from.x(), from.y(), at.heading};
  cv::Mat img;
  view.render({pose, {}, pose, 0.0}, img);
  const auto c = view.renderer().project({p0[0].center.x(), p0[0].center.y(), 1.0}, pose);
  ASSERT_TRUE(c);
  const int id = view.renderer().patchAt(static_cast<int>(c->x()), static_cast<int>(c->y()));
  ASSERT_GE(id, static_cast<int>(view.scene().patches.size())) << "a dynamic patch is in front";
}

}  // namespace
}  // namespace linenav::sim
