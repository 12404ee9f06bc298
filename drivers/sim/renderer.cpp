// SPDX-License-Identifier: MIT
// Renderer: per-pixel inverse mapping of textured planar patches.
//
// For each patch the map from pixel (x, y) to plane coordinates (s, t) is a homography and
// 1/Z is linear in (x, y). Pass 1 rasterises each patch's clipped, projected outline and
// keeps the nearest patch id per pixel centre (depth test on 1/Z, no division). Pass 2
// shades each pixel once from its patch's homography with a mip-mapped texture lookup.
// Pixels next to a different id are edge pixels: there the coverage of each neighbouring
// patch is computed from the signed distance (in pixels) of the pixel centre to its
// rectangle, and the patches are blended front to back. This gives anti-aliased edges at a
// fraction of the cost of supersampling, independent of drawing order.
#include "linenav/drivers/sim/renderer.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace linenav::sim {

namespace {

// Per-patch frame coefficients, laid out flat for the shading loop.
struct Xf {
  float iz[3];  // 1/Z = iz0 + izx * x + izy * y
  float ss[3];  // s * (1/Z)
  float tt[3];  // t * (1/Z)
  float w, h;
  float dens_x, dens_y, tex_s, tex_t;
  float gain;
  float gain_s, gain_t;  // change of gain per metre along u and v (lighting zones)
  int texture;
  int visible;
};
constexpr std::size_t kXfFloats = sizeof(Xf) / sizeof(float);
static_assert(sizeof(Xf) % sizeof(float) == 0);

// Mild fall-off with distance, as from ceiling lights far ahead: 1 / (1 + (Z / 20 m)^2).
constexpr float kAtten = 1.0f / (20.0f * 20.0f);

// round(log2(fp)) from the float's exponent bits (std::ilogb is a library call).
inline int mipLevel(float fp) noexcept {
  if (fp < 1.41421f) return 0;
  std::uint32_t bits = 0;
  const float scaled = fp * 1.41421f;
  std::memcpy(&bits, &scaled, sizeof bits);
  return static_cast<int>((bits >> 23) & 0xffu) - 127;
}

// Shading of a pixel well inside one patch: the hot loop. `xf` is a local copy so the
// compiler keeps it in registers across the stores to the output row.
inline float interiorValue(const Xf& xf, const Texture& tex, float x, float y) noexcept {
  const float iz = xf.iz[0] + xf.iz[1] * x + xf.iz[2] * y;
  // One division for both 1/iz and the fall-off 1 / (1 + k / iz^2) = iz^2 / (iz^2 + k).
  const float d = iz * iz + kAtten;
  const float r = 1.0f / (iz * d);
  const float inv = r * d;
  const float atten = r * iz * iz * iz;
  float s = (xf.ss[0] + xf.ss[1] * x + xf.ss[2] * y) * inv;
  float t = (xf.tt[0] + xf.tt[1] * x + xf.tt[2] * y) * inv;
  const float dsdx = (xf.ss[1] - s * xf.iz[1]) * inv;
  const float dsdy = (xf.ss[2] - s * xf.iz[2]) * inv;
  const float dtdx = (xf.tt[1] - t * xf.iz[1]) * inv;
  const float dtdy = (xf.tt[2] - t * xf.iz[2]) * inv;
  s = std::clamp(s, 0.0f, xf.w);
  t = std::clamp(t, 0.0f, xf.h);
  const float fp =
      std::max((std::abs(dsdx) + std::abs(dsdy)) * xf.dens_x, (std::abs(dtdx) + std::abs(dtdy)) * xf.dens_y) * 0.8f;
  const float gain = xf.gain + xf.gain_s * s + xf.gain_t * t;
  return tex.sample((s + xf.tex_s) * xf.dens_x, (t + xf.tex_t) * xf.dens_y, mipLevel(fp)) * gain * atten;
}

struct Sample {
  float iz = 0.0f;
  float value = 0.0f;
  float coverage = 0.0f;
};

}  // namespace

core::Intrinsics defaultIntrinsics() {
  core::Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 500.0;
  k.fy = 500.0;
  k.cx = 319.5;
  k.cy = 239.5;
  return k;
}

Eigen::Isometry3d worldToCamera(const core::Pose2& robot, const CameraMount& mount) {
  const double c = std::cos(robot.theta);
  const double s = std::sin(robot.theta);
  const Eigen::Vector3d forward(c, s, 0.0);
  const Eigen::Vector3d up(0, 0, 1);
  const Eigen::Vector3d right(s, -c, 0.0);
  const double ct = std::cos(mount.tilt);
  const double st = std::sin(mount.tilt);
  const Eigen::Vector3d z_axis = ct * forward + st * up;
  const Eigen::Vector3d y_axis = st * forward - ct * up;
  Eigen::Matrix3d r;
  r.row(0) = right.transpose();
  r.row(1) = y_axis.transpose();
  r.row(2) = z_axis.transpose();
  const Eigen::Vector3d centre(robot.x + mount.delta * c, robot.y + mount.delta * s, mount.height);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = -r * centre;
  return t;
}

Renderer::Renderer(Scene scene, core::Intrinsics intrinsics, CameraMount mount)
    : scene_(std::move(scene)), intrinsics_(intrinsics), mount_(mount) {
  if (!intrinsics_.valid()) throw std::invalid_argument("renderer: intrinsics need width, height, fx, fy > 0");
  for (const TextureSpec& spec : scene_.textures) {
    texture_specs_.push_back(spec);
    textures_.push_back(makeTexture(spec));
  }
  patch_gain_.assign(scene_.patches.size(), 1.0f);
  canvas_w_ = intrinsics_.width;
  canvas_h_ = intrinsics_.height;
  canvas_cx_ = intrinsics_.cx;
  canvas_cy_ = intrinsics_.cy;
  if (intrinsics_.hasDistortion()) {
    // Where each output pixel looks in the ideal pinhole image; the canvas grows to hold it.
    std::vector<cv::Point2f> pixels;
    pixels.reserve(static_cast<std::size_t>(intrinsics_.width * intrinsics_.height));
    for (int y = 0; y < intrinsics_.height; ++y) {
      for (int x = 0; x < intrinsics_.width; ++x) pixels.emplace_back(static_cast<float>(x), static_cast<float>(y));
    }
    const cv::Matx33d k(intrinsics_.fx, 0, intrinsics_.cx, 0, intrinsics_.fy, intrinsics_.cy, 0, 0, 1);
    const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(intrinsics_.distortion.data()));
    std::vector<cv::Point2f> ideal;
    cv::undistortPoints(pixels, ideal, k, dist, cv::noArray(), k,
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-6));
    float min_x = 0, min_y = 0, max_x = static_cast<float>(intrinsics_.width - 1);
    float max_y = static_cast<float>(intrinsics_.height - 1);
    for (const auto& p : ideal) {
      min_x = std::min(min_x, p.x);
      min_y = std::min(min_y, p.y);
      max_x = std::max(max_x, p.x);
      max_y = std::max(max_y, p.y);
    }
    const int left = static_cast<int>(std::ceil(-min_x)) + 2;
    const int top = static_cast<int>(std::ceil(-min_y)) + 2;
    canvas_w_ = static_cast<int>(std::ceil(max_x)) + left + 3;
    canvas_h_ = static_cast<int>(std::ceil(max_y)) + top + 3;
    canvas_cx_ = intrinsics_.cx + left;
    canvas_cy_ = intrinsics_.cy + top;
    map_x_.create(intrinsics_.height, intrinsics_.width, CV_32F);
    map_y_.create(intrinsics_.height, intrinsics_.width, CV_32F);
    for (int y = 0; y < intrinsics_.height; ++y) {
      for (int x = 0; x < intrinsics_.width; ++x) {
        const auto& p = ideal[static_cast<std::size_t>(y * intrinsics_.width + x)];
        map_x_.at<float>(y, x) = p.x + static_cast<float>(left);
        map_y_.at<float>(y, x) = p.y + static_cast<float>(top);
      }
    }
  }
  depth_.create(canvas_h_, canvas_w_);
  ids_.create(canvas_h_, canvas_w_);
  radiance_.create(canvas_h_, canvas_w_);
}

void Renderer::setPatchGain(int patch, float gain) {
  if (patch < 0 || static_cast<std::size_t>(patch) >= patch_gain_.size()) {
    throw std::out_of_range("renderer: no patch " + std::to_string(patch));
  }
  patch_gain_[static_cast<std::size_t>(patch)] = gain;
}

int Renderer::textureIndex(const TextureSpec& spec) {
  for (std::size_t i = 0; i < texture_specs_.size(); ++i) {
    if (texture_specs_[i] == spec) return static_cast<int>(i);
  }
  texture_specs_.push_back(spec);
  textures_.push_back(makeTexture(spec));
  return static_cast<int>(textures_.size()) - 1;
}

void Renderer::setDynamic(const Scene& extra) {
  dynamic_.clear();
  for (const Patch& p : extra.patches) {
    Patch q = p;
    q.texture = textureIndex(extra.textures.at(static_cast<std::size_t>(p.texture)));
    dynamic_.push_back(q);
  }
}

int Renderer::patchAt(int x, int y) const {
  const int cx = x + static_cast<int>(std::lround(canvas_cx_ - intrinsics_.cx));
  const int cy = y + static_cast<int>(std::lround(canvas_cy_ - intrinsics_.cy));
  if (cx < 0 || cy < 0 || cx >= canvas_w_ || cy >= canvas_h_) return -1;
  return ids_(cy, cx);
}

std::optional<Eigen::Vector2d> Renderer::project(const Eigen::Vector3d& world, const core::Pose2& robot) const {
  const Eigen::Vector3d c = worldToCamera(robot, mount_) * world;
  if (c.z() <= kNear) return std::nullopt;
  double x = c.x() / c.z();
  double y = c.y() / c.z();
  if (intrinsics_.hasDistortion()) {
    const auto& d = intrinsics_.distortion;
    const double r2 = x * x + y * y;
    const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
    const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    x = xd;
    y = yd;
  }
  return Eigen::Vector2d(intrinsics_.fx * x + intrinsics_.cx, intrinsics_.fy * y + intrinsics_.cy);
}

void Renderer::rasterise(const core::Pose2& robot) {
  const Eigen::Isometry3d w2c = worldToCamera(robot, mount_);
  const Eigen::Matrix3d r = w2c.linear();
  const double a = 1.0 / intrinsics_.fx;
  const double b = -canvas_cx_ / intrinsics_.fx;
  const double c = 1.0 / intrinsics_.fy;
  const double d = -canvas_cy_ / intrinsics_.fy;
  // A . ray(x, y) as a linear form in (x, y).
  auto form = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector3d(v.x() * b + v.y() * d + v.z(), v.x() * a, v.y() * c);
  };

  all_.clear();
  for (const Patch& p : scene_.patches) all_.push_back(&p);
  for (const Patch& p : dynamic_) all_.push_back(&p);
  xf_.assign(all_.size() * kXfFloats, 0.0f);
  depth_.setTo(0.0f);
  ids_.setTo(-1);

  for (std::size_t i = 0; i < all_.size(); ++i) {
    const Patch& p = *all_[i];
    Xf& xf = *reinterpret_cast<Xf*>(&xf_[i * kXfFloats]);
    const Eigen::Vector3d pc = w2c * p.origin;
    const Eigen::Vector3d uc = r * p.u;
    const Eigen::Vector3d vc = r * p.v;
    const Eigen::Vector3d nc = uc.cross(vc);
    const double dn = nc.dot(pc);
    xf.visible = 0;
    if (std::abs(dn) < 1e-9) continue;  // seen edge-on
    const Eigen::Vector3d iz = form(nc) / dn;
    const Eigen::Vector3d ss = form(uc) - uc.dot(pc) * iz;
    const Eigen::Vector3d tt = form(vc) - vc.dot(pc) * iz;
    for (int k = 0; k < 3; ++k) {
      xf.iz[k] = static_cast<float>(iz[k]);
      xf.ss[k] = static_cast<float>(ss[k]);
      xf.tt[k] = static_cast<float>(tt[k]);
    }
    const Texture& tex = textures_[static_cast<std::size_t>(p.texture)];
    xf.w = static_cast<float>(p.width);
    xf.h = static_cast<float>(p.height);
    xf.dens_x = static_cast<float>(tex.texels_per_m_x);
    xf.dens_y = static_cast<float>(tex.texels_per_m_y);
    xf.tex_s = static_cast<float>(p.tex_s);
    xf.tex_t = static_cast<float>(p.tex_t);
    const float gain = i < patch_gain_.size() ? patch_gain_[i] : 1.0f;
    xf.gain = p.shade * gain;
    xf.gain_s = p.shade_du * gain;
    xf.gain_t = p.shade_dv * gain;
    xf.texture = p.texture;

    // Outline in the camera frame, clipped to z >= near (Sutherland-Hodgman, one plane).
    const std::array<Eigen::Vector3d, 4> corners = {pc, pc + p.width * uc, pc + p.width * uc + p.height * vc,
                                                    pc + p.height * vc};
    std::array<Eigen::Vector2d, 8> poly;
    int n = 0;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d& e0 = corners[static_cast<std::size_t>(k)];
      const Eigen::Vector3d& e1 = corners[static_cast<std::size_t>((k + 1) % 4)];
      const bool in0 = e0.z() >= kNear;
      const bool in1 = e1.z() >= kNear;
      auto proj = [&](const Eigen::Vector3d& q) {
        return Eigen::Vector2d(intrinsics_.fx * q.x() / q.z() + canvas_cx_, intrinsics_.fy * q.y() / q.z() + canvas_cy_);
      };
      if (in0) poly[static_cast<std::size_t>(n++)] = proj(e0);
      if (in0 != in1) {
        const double t = (kNear - e0.z()) / (e1.z() - e0.z());
        poly[static_cast<std::size_t>(n++)] = proj(e0 + t * (e1 - e0));
      }
    }
    if (n < 3) continue;
    double min_y = poly[0].y(), max_y = poly[0].y(), min_x = poly[0].x(), max_x = poly[0].x();
    for (int k = 1; k < n; ++k) {
      min_y = std::min(min_y, poly[static_cast<std::size_t>(k)].y());
      max_y = std::max(max_y, poly[static_cast<std::size_t>(k)].y());
      min_x = std::min(min_x, poly[static_cast<std::size_t>(k)].x());
      max_x = std::max(max_x, poly[static_cast<std::size_t>(k)].x());
    }
    if (max_x < -1 || min_x > canvas_w_ || max_y < -1 || min_y > canvas_h_) continue;
    xf.visible = 1;
    // Pixel centres (x, y) with ceil(lo) <= coordinate < ceil(hi): shared edges of adjacent
    // patches give every pixel to exactly one of them.
    const int y0 = std::max(0, static_cast<int>(std::ceil(min_y)));
    const int y1 = std::min(canvas_h_, static_cast<int>(std::ceil(max_y)));
    const float iz0 = xf.iz[0], izx = xf.iz[1], izy = xf.iz[2];
    const int id = static_cast<int>(i);
    for (int y = y0; y < y1; ++y) {
      double lo = 1e30, hi = -1e30;
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d& e0 = poly[static_cast<std::size_t>(k)];
        const Eigen::Vector2d& e1 = poly[static_cast<std::size_t>((k + 1) % n)];
        if ((e0.y() <= y && e1.y() > y) || (e1.y() <= y && e0.y() > y)) {
          const double x = e0.x() + (y - e0.y()) * (e1.x() - e0.x()) / (e1.y() - e0.y());
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
      }
      if (hi < lo) continue;
      const int x0 = std::max(0, static_cast<int>(std::ceil(lo)));
      const int x1 = std::min(canvas_w_, static_cast<int>(std::ceil(hi)));
      float* zrow = depth_.ptr<float>(y);
      int* idrow = ids_.ptr<int>(y);
      const float base = iz0 + izy * static_cast<float>(y);
      for (int x = x0; x < x1; ++x) {
        const float z = base + izx * static_cast<float>(x);
        if (z > zrow[x]) {
          zrow[x] = z;
          idrow[x] = id;
        }
      }
    }
  }
}

void Renderer::shade() {
  const float background = 0.0f;
  const bool dims = !dim_spots_.empty();

  auto sampleAt = [&](int id, float x, float y, bool need_coverage) -> Sample {
    Sample out;
    const Xf& xf = *reinterpret_cast<const Xf*>(&xf_[static_cast<std::size_t>(id) * kXfFloats]);
    const float iz = xf.iz[0] + xf.iz[1] * x + xf.iz[2] * y;
    out.iz = iz;
    if (iz <= 0.0f || iz > static_cast<float>(1.0 / kNear)) return out;
    const float inv = 1.0f / iz;
    float s = (xf.ss[0] + xf.ss[1] * x + xf.ss[2] * y) * inv;
    float t = (xf.tt[0] + xf.tt[1] * x + xf.tt[2] * y) * inv;
    const float dsdx = (xf.ss[1] - s * xf.iz[1]) * inv;
    const float dsdy = (xf.ss[2] - s * xf.iz[2]) * inv;
    const float dtdx = (xf.tt[1] - t * xf.iz[1]) * inv;
    const float dtdy = (xf.tt[2] - t * xf.iz[2]) * inv;
    if (need_coverage) {
      const float gs = std::sqrt(dsdx * dsdx + dsdy * dsdy) + 1e-12f;
      const float gt = std::sqrt(dtdx * dtdx + dtdy * dtdy) + 1e-12f;
      const float inside = std::min(std::min(s, xf.w - s) / gs, std::min(t, xf.h - t) / gt);
      out.coverage = std::clamp(0.5f + inside, 0.0f, 1.0f);
    } else {
      out.coverage = 1.0f;
    }
    s = std::clamp(s, 0.0f, xf.w);
    t = std::clamp(t, 0.0f, xf.h);
    const float fp = std::max((std::abs(dsdx) + std::abs(dsdy)) * xf.dens_x, (std::abs(dtdx) + std::abs(dtdy)) * xf.dens_y) * 0.8f;
    const int level = mipLevel(fp);
    const Texture& tex = textures_[static_cast<std::size_t>(xf.texture)];
    float v = tex.sample((s + xf.tex_s) * xf.dens_x, (t + xf.tex_t) * xf.dens_y, level);
    v *= (xf.gain + xf.gain_s * s + xf.gain_t * t) / (1.0f + inv * inv * kAtten);
    if (dims) {
      const Patch& p = *all_[static_cast<std::size_t>(id)];
      const Eigen::Vector3d w = p.point(s, t);
      for (const DimSpot& spot : dim_spots_) {
        const double d2 = (w - spot.center).squaredNorm() / (spot.radius * spot.radius);
        v *= static_cast<float>(1.0 - spot.depth * std::exp(-d2));
      }
    }
    out.value = v;
    return out;
  };

  const int w = canvas_w_;
  const int h = canvas_h_;
  Xf cached{};
  const Texture* cached_tex = nullptr;
  int cached_id = -1;
  for (int y = 0; y < h; ++y) {
    const int* row = ids_.ptr<int>(y);
    const int* up = ids_.ptr<int>(std::max(0, y - 1));
    const int* down = ids_.ptr<int>(std::min(h - 1, y + 1));
    float* out = radiance_.ptr<float>(y);
    const float fy = static_cast<float>(y);
    for (int x = 0; x < w; ++x) {
      const int id = row[x];
      const int xl = std::max(0, x - 1);
      const int xr = std::min(w - 1, x + 1);
      const bool edge = row[xl] != id || row[xr] != id || up[x] != id || down[x] != id || up[xl] != id ||
                        up[xr] != id || down[xl] != id || down[xr] != id;
      const float fx = static_cast<float>(x);
      if (!edge) {
        if (id < 0) {
          out[x] = background;
        } else if (dims) {
          out[x] = sampleAt(id, fx, fy, false).value;
        } else {
          if (id != cached_id) {
            cached = *reinterpret_cast<const Xf*>(&xf_[static_cast<std::size_t>(id) * kXfFloats]);
            cached_tex = &textures_[static_cast<std::size_t>(cached.texture)];
            cached_id = id;
          }
          out[x] = interiorValue(cached, *cached_tex, fx, fy);
        }
        continue;
      }
      // Distinct neighbouring patches.
      std::array<int, 8> cand{};
      int nc = 0;
      for (int v : {row[xl], row[xr], up[x], down[x], up[xl], up[xr], down[xl], down[xr]}) {
        if (v == id || v < 0) continue;
        bool seen = false;
        for (int k = 0; k < nc; ++k) seen = seen || cand[static_cast<std::size_t>(k)] == v;
        if (!seen) cand[static_cast<std::size_t>(nc++)] = v;
      }
      Sample own;
      if (id >= 0) {
        own = sampleAt(id, fx, fy, true);
      } else {
        own.iz = 0.0f;
        own.value = background;
        own.coverage = 1.0f;
      }
      std::array<Sample, 8> front{};
      int nf = 0;
      Sample behind;
      bool have_behind = false;
      for (int k = 0; k < nc; ++k) {
        const Sample q = sampleAt(cand[static_cast<std::size_t>(k)], fx, fy, true);
        if (q.iz <= 0.0f || q.coverage <= 0.0f) continue;
        if (q.iz > own.iz) {
          front[static_cast<std::size_t>(nf++)] = q;
        } else if (!have_behind || q.coverage > behind.coverage ||
                   (q.coverage == behind.coverage && q.iz > behind.iz)) {
          behind = q;
          have_behind = true;
        }
      }
      float value = own.value;
      if (own.coverage < 1.0f) {
        const float under = have_behind ? behind.value : (id < 0 ? background : own.value);
        value = own.coverage * own.value + (1.0f - own.coverage) * under;
      }
      // Nearer patches last.
      for (int k = 1; k < nf; ++k) {  // insertion sort: nf is tiny
        for (int j = k; j > 0 && front[static_cast<std::size_t>(j)].iz < front[static_cast<std::size_t>(j - 1)].iz; --j) {
          std::swap(front[static_cast<std::size_t>(j)], front[static_cast<std::size_t>(j - 1)]);
        }
      }
      for (int k = 0; k < nf; ++k) {
        const Sample& q = front[static_cast<std::size_t>(k)];
        value = q.coverage * q.value + (1.0f - q.coverage) * value;
      }
      out[x] = value;
    }
  }
}

const cv::Mat1f& Renderer::renderRadiance(const core::Pose2& robot) {
  rasterise(robot);
  shade();
  if (global_gain_ != 1.0f) radiance_ *= global_gain_;
  if (!intrinsics_.hasDistortion()) return radiance_;
  cv::remap(radiance_, distorted_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return distorted_;
}

void Renderer::tintLast(const cv::Mat1f& radiance, cv::Mat3f& out) {
  // Per-pixel surface tint on the canvas (where the ids are), warped like the gray frame,
  // times the (possibly perturbed) gray radiance of the output.
  colour_.create(canvas_h_, canvas_w_);
  for (int y = 0; y < canvas_h_; ++y) {
    const int* ids = ids_.ptr<int>(y);
    cv::Vec3f* c = colour_.ptr<cv::Vec3f>(y);
    for (int x = 0; x < canvas_w_; ++x) {
      const int id = ids[x];
      const std::array<float, 3> t = id >= 0 ? all_[static_cast<std::size_t>(id)]->tint : std::array<float, 3>{1, 1, 1};
      c[x] = cv::Vec3f(t[0], t[1], t[2]);
    }
  }
  const cv::Mat3f* tint = &colour_;
  if (intrinsics_.hasDistortion()) {
    cv::remap(colour_, colour_distorted_, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(1));
    tint = &colour_distorted_;
  }
  out.create(radiance.rows, radiance.cols);
  for (int y = 0; y < radiance.rows; ++y) {
    const float* g = radiance.ptr<float>(y);
    const cv::Vec3f* t = tint->ptr<cv::Vec3f>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < radiance.cols; ++x) o[x] = t[x] * g[x];
  }
}

void Renderer::renderColour(const core::Pose2& robot, cv::Mat& out) {
  const cv::Mat1f& radiance = renderRadiance(robot);
  tintLast(radiance, colour_out_);
  if (out.rows != intrinsics_.height || out.cols != intrinsics_.width || out.type() != CV_8UC3) {
    out.create(intrinsics_.height, intrinsics_.width, CV_8UC3);
  }
  colour_out_.convertTo(out, CV_8U);
}

void Renderer::render(const core::Pose2& robot, cv::Mat& out) {
  const cv::Mat1f& radiance = renderRadiance(robot);
  if (out.rows != intrinsics_.height || out.cols != intrinsics_.width || out.type() != CV_8UC1) {
    out.create(intrinsics_.height, intrinsics_.width, CV_8UC1);
  }
  radiance.convertTo(out, CV_8U);
}

}  // namespace linenav::sim
