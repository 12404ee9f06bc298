// SPDX-License-Identifier: MIT
// CPU renderer of the simulated world: what the robot's camera sees at a robot pose.
//
// Guarantees:
// - Pinhole projection with the given intrinsics: a world point X seen from robot pose
//   (x, y, theta) lands at u = fx * X_c / Z_c + cx, v = fy * Y_c / Z_c + cy (pixel centres at
//   integer coordinates, as OpenCV), where the camera frame has x right, y down, z along the
//   optical axis, its centre at (x + delta cos theta, y + delta sin theta, height) and the
//   axis pitched up by `tilt`. With distortion coefficients set, the ideal image is warped
//   with OpenCV's radial-tangential model, so cv::undistortPoints inverts it.
// - Visibility is exact per pixel centre (depth test on 1/Z); surfaces closer than `near`
//   are clipped. Patch boundaries are anti-aliased analytically (coverage from the signed
//   distance to the boundary), so a straight edge stays one straight step; textures are
//   mip-mapped so distant detail fades rather than aliasing.
// - render() writes CV_8UC1 of the intrinsics' size; when `out` already has that size and
//   type it is written in place. The renderer keeps its buffers between frames, so a
//   steady stream of renders does not allocate (one thread per Renderer).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <optional>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/drivers/sim/texture.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

// The paper's default camera: 640x480, fx = fy = 500, principal point at the centre.
[[nodiscard]] core::Intrinsics defaultIntrinsics();

// World-to-camera transform for the camera on a robot at `robot`.
[[nodiscard]] Eigen::Isometry3d worldToCamera(const core::Pose2& robot, const CameraMount& mount);

class Renderer {
 public:
  Renderer(Scene scene, core::Intrinsics intrinsics, CameraMount mount = {});
  // Frame buffers refer into the scene; a renderer stays where it was built.
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // The view from the robot at `robot` as 8-bit gray.
  void render(const core::Pose2& robot, cv::Mat& out);
  // The same view in colour (CV_8UC3, BGR): the gray frame tinted per surface.
  void renderColour(const core::Pose2& robot, cv::Mat& out);
  // Colours a gray radiance of the last rendered frame (e.g. after sensor effects) with
  // the tint of the surface seen at each pixel: BGR float.
  void tintLast(const cv::Mat1f& radiance, cv::Mat3f& out);
  // The same view as float radiance (0..255, before clipping) for sensor effects; the
  // reference stays valid until the next call.
  [[nodiscard]] const cv::Mat1f& renderRadiance(const core::Pose2& robot);

  // Pixel where a world point projects (with distortion when set); nullopt behind the camera.
  [[nodiscard]] std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world, const core::Pose2& robot) const;

  // Lighting controls used by perturbations.
  void setGlobalGain(float gain) noexcept { global_gain_ = gain; }
  void setPatchGain(int patch, float gain);
  struct DimSpot {
    Eigen::Vector3d center;
    double radius = 2.0;  // m
    double depth = 0.5;   // brightness lost at the centre, 0..1
  };
  void setDimSpots(std::vector<DimSpot> spots) { dim_spots_ = std::move(spots); }
  // Extra patches drawn on top of the scene this frame (people); their texture indices
  // refer to extra.textures.
  void setDynamic(const Scene& extra);

  [[nodiscard]] const Scene& scene() const noexcept { return scene_; }
  [[nodiscard]] const core::Intrinsics& intrinsics() const noexcept { return intrinsics_; }
  [[nodiscard]] const CameraMount& mount() const noexcept { return mount_; }
  // Index of the patch seen at a pixel centre in the last frame (-1 = nothing); the
  // dynamic patches follow the scene's.
  [[nodiscard]] int patchAt(int x, int y) const;

  static constexpr double kNear = 0.05;  // m

 private:
  struct Projected;
  void rasterise(const core::Pose2& robot);
  void shade();
  int textureIndex(const TextureSpec& spec);

  Scene scene_;
  core::Intrinsics intrinsics_;
  CameraMount mount_;
  std::vector<Texture> textures_;
  std::vector<TextureSpec> texture_specs_;
  std::vector<float> patch_gain_;
  std::vector<Patch> dynamic_;
  std::vector<DimSpot> dim_spots_;
  float global_gain_ = 1.0f;

  // Ideal pinhole canvas (bigger than the output when distortion is set).
  int canvas_w_ = 0;
  int canvas_h_ = 0;
  double canvas_cx_ = 0.0;
  double canvas_cy_ = 0.0;
  cv::Mat1f depth_;  // 1/Z of the nearest surface, 0 = nothing
  cv::Mat1i ids_;
  cv::Mat1f radiance_;
  cv::Mat1f distorted_;
  cv::Mat3f colour_;
  cv::Mat3f colour_distorted_;
  cv::Mat3f colour_out_;
  cv::Mat map_x_;
  cv::Mat map_y_;
  std::vector<float> xf_;  // per-patch plane coefficients of the current frame
  std::vector<const Patch*> all_;
};

}  // namespace linenav::sim
