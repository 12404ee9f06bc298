// SPDX-License-Identifier: MIT
// Perturbations: parsing, world edits, and the perturbed view.
#include "linenav/drivers/sim/perturb.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "linenav/drivers/sim/kinematics.hpp"

namespace linenav::sim {

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::stringstream in(s);
  while (std::getline(in, item, sep)) out.push_back(item);
  return out;
}

double number(const std::string& item, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw std::invalid_argument("perturbation '" + item + "': '" + text + "' is not a number");
  }
}

}  // namespace

Perturbations parsePerturbations(const std::string& list, std::uint64_t seed) {
  Perturbations p;
  p.seed = seed;
  for (const std::string& item : split(list, ',')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("perturbation '" + item + "': expected NAME=VALUE");
    const std::string key = item.substr(0, eq);
    const std::string value = item.substr(eq + 1);
    auto bounded = [&](double lo, double hi) {
      const double v = number(item, value);
      if (v < lo || v > hi) {
        throw std::invalid_argument("perturbation '" + item + "': must be in [" + std::to_string(lo) + ", " +
                                    std::to_string(hi) + "]");
      }
      return v;
    };
    if (key == "noise") {
      p.noise_sigma = bounded(0, 100);
    } else if (key == "exposure") {
      p.exposure = bounded(0.05, 10);
    } else if (key == "drift") {
      p.drift = bounded(0, 0.9);
    } else if (key == "dead_light") {
      for (const std::string& i : split(value, ':')) p.dead_lights.push_back(static_cast<int>(number(item, i)));
    } else if (key == "blur") {
      p.blur_s = bounded(0, 1);
    } else if (key == "vignette") {
      p.vignette = bounded(0, 0.95);
    } else if (key == "people") {
      p.people = static_cast<int>(bounded(0, 50));
    } else if (key == "remove") {
      for (const std::string& id : split(value, ':')) p.remove.push_back(id);
    } else if (key == "move") {
      const auto parts = split(value, ':');
      if (parts.size() != 3) throw std::invalid_argument("perturbation '" + item + "': expected move=ID:DX:DY");
      p.move.emplace_back(parts[0], Eigen::Vector2d(number(item, parts[1]), number(item, parts[2])));
    } else if (key == "add") {
      p.add_boxes = static_cast<int>(bounded(0, 100));
    } else if (key == "doors") {
      if (value != "open" && value != "close" && value != "toggle") {
        throw std::invalid_argument("perturbation '" + item + "': expected doors=open, close or toggle");
      }
      p.doors = value;
    } else {
      throw std::invalid_argument("perturbation '" + item +
                                  "': unknown (known: noise, exposure, drift, dead_light, blur, vignette, people, "
                                  "remove, move, add, doors)");
    }
  }
  return p;
}

WorldDesc applyWorldEdits(WorldDesc world, const Perturbations& p) {
  auto find = [&](const std::string& id) {
    for (std::size_t i = 0; i < world.boxes.size(); ++i) {
      if (world.boxes[i].id == id) return i;
    }
    std::string known;
    for (const BoxDesc& b : world.boxes) known += (known.empty() ? "" : ", ") + b.id;
    throw std::invalid_argument("perturbation: world '" + world.name + "' has no box '" + id + "' (boxes: " + known + ")");
  };
  for (const auto& [id, offset] : p.move) world.boxes[find(id)].center += offset;
  for (const std::string& id : p.remove) world.boxes.erase(world.boxes.begin() + static_cast<std::ptrdiff_t>(find(id)));
  if (!p.doors.empty()) {
    for (WallDesc& wall : world.walls) {
      for (WallItem& item : wall.items) {
        if (item.kind != WallItem::Kind::Door) continue;
        item.open = p.doors == "open" ? true : p.doors == "close" ? false : !item.open;
      }
    }
  }
  if (p.add_boxes > 0) {
    // New boxes against the walls, clear of the taught path by the robot's radius.
    std::mt19937_64 rng(p.seed * 0x9E3779B97F4A7C15ull + 17);
    const Path path(world.path.waypoints);
    int added = 0;
    for (int attempt = 0; attempt < 200 * p.add_boxes && added < p.add_boxes; ++attempt) {
      const WallDesc& wall = world.walls[rng() % world.walls.size()];
      const double len = (wall.to - wall.from).norm();
      const Eigen::Vector2d d = (wall.to - wall.from) / len;
      const Eigen::Vector2d n(-d.y(), d.x());
      std::uniform_real_distribution<double> u(0.0, 1.0);
      BoxDesc b;
      b.id = "added" + std::to_string(added);
      b.size = {0.35 + 0.3 * u(rng), 0.3 + 0.2 * u(rng), 0.35 + 0.5 * u(rng)};
      b.center = wall.from + (0.4 + (len - 0.8) * u(rng)) * d + (b.size.y() / 2 + 0.03) * n;
      b.yaw = std::atan2(d.y(), d.x());
      b.seed = static_cast<std::uint32_t>(rng());
      b.texture = "cardboard";
      const double reach = std::hypot(b.size.x(), b.size.y()) / 2;
      if (len < 1.0 || std::abs(path.project(b.center).lateral) < world.robot_radius + 0.15 + reach) continue;
      world.boxes.push_back(b);
      ++added;
    }
  }
  return world;
}

PerturbedView::PerturbedView(const WorldDesc& world, Perturbations p, core::Intrinsics intrinsics, CameraMount mount)
    : p_(std::move(p)), rng_(p_.seed * 2654435761ull + 1) {
  Scene scene = buildScene(applyWorldEdits(world, p_));
  std::vector<int> lights = scene.light_patches;
  std::vector<Renderer::DimSpot> spots;
  for (int i : p_.dead_lights) {
    if (i < 0 || static_cast<std::size_t>(i) >= lights.size()) {
      throw std::invalid_argument("perturbation dead_light=" + std::to_string(i) + ": world '" + world.name +
                                  "' has lights 0.." + std::to_string(static_cast<int>(lights.size()) - 1));
    }
    const Patch& panel = scene.patches[static_cast<std::size_t>(lights[static_cast<std::size_t>(i)])];
    spots.push_back({panel.point(panel.width / 2, panel.height / 2), 2.2, 0.45});
  }
  renderer_ = std::make_unique<Renderer>(std::move(scene), intrinsics, mount);
  for (int i : p_.dead_lights) renderer_->setPatchGain(lights[static_cast<std::size_t>(i)], 0.3f);
  renderer_->setDimSpots(spots);
  const Path& path = renderer_->scene().path;
  std::mt19937_64 rng(p_.seed * 31 + 7);
  for (int i = 0; i < p_.people; ++i) {
    people_along_.push_back(path.length() * (i + 0.5 + 0.3 * (std::uniform_real_distribution<double>(-1, 1)(rng))) /
                            p_.people);
    people_phase_.push_back(std::uniform_real_distribution<double>(0, 2 * std::numbers::pi)(rng));
  }
  if (p_.vignette > 0) {
    vignette_.create(intrinsics.height, intrinsics.width);
    const double r2max = intrinsics.cx * intrinsics.cx + intrinsics.cy * intrinsics.cy;
    for (int y = 0; y < vignette_.rows; ++y) {
      for (int x = 0; x < vignette_.cols; ++x) {
        const double r2 = ((x - intrinsics.cx) * (x - intrinsics.cx) + (y - intrinsics.cy) * (y - intrinsics.cy)) / r2max;
        vignette_(y, x) = static_cast<float>(1.0 - p_.vignette * r2);
      }
    }
  }
}

std::vector<BoxDesc> PerturbedView::people(double t) const {
  std::vector<BoxDesc> out;
  const Path& path = renderer_->scene().path;
  for (std::size_t i = 0; i < people_along_.size(); ++i) {
    // Each person walks back and forth across the path (0.8 m either side).
    const double along = people_along_[i];
    const Path::Projection at = path.project(path.pointAt(along));
    const double swing = 0.8 * std::sin(p_.people_speed * t / 0.8 + people_phase_[i]);
    const Eigen::Vector2d n(-std::sin(at.heading), std::cos(at.heading));
    BoxDesc b;
    b.id = "person" + std::to_string(i);
    b.kind = "person";
    b.texture = "person";
    b.center = path.pointAt(along) + swing * n;
    b.size = {0.3, 0.48, 1.7};
    b.yaw = at.heading;
    b.seed = static_cast<std::uint32_t>(p_.seed * 101 + i);
    out.push_back(b);
  }
  return out;
}

void PerturbedView::setStandingPeople(std::vector<BoxDesc> people) {
  standing_ = std::move(people);
  standing_changed_ = true;
}

const cv::Mat1f& PerturbedView::radiance(const PoseSample& sample) {
  if (p_.people > 0 || standing_changed_) {
    WorldDesc crowd;
    if (p_.people > 0) crowd.boxes = people(sample.time_s);
    crowd.boxes.insert(crowd.boxes.end(), standing_.begin(), standing_.end());
    renderer_->setDynamic(buildScene(crowd));
    standing_changed_ = false;
  }
  if (!p_.imageEffects()) return renderer_->renderRadiance(sample.pose);
  const core::Intrinsics& k = renderer_->intrinsics();
  const int n = p_.blur_s > 0 ? std::max(2, p_.blur_samples) : 1;
  accum_.create(k.height, k.width);
  accum_.setTo(0.0f);
  for (int i = n - 1; i >= 0; --i) {
    // Sub-frames over the exposure that ends at the capture pose (rendered last, so the
    // surface ids used for colour are the capture pose's).
    const double back = n > 1 ? -p_.blur_s * i / (n - 1) : 0.0;
    const core::Pose2 pose = integrateArc(sample.pose, sample.velocity.v, sample.velocity.omega, back);
    accum_ += renderer_->renderRadiance(pose);
  }
  double gain = p_.exposure / n;
  if (p_.drift != 0.0) gain *= 1.0 + p_.drift * std::sin(2 * std::numbers::pi * sample.time_s / 20.0);
  accum_ *= gain;
  if (!vignette_.empty()) cv::multiply(accum_, vignette_, accum_);
  if (p_.noise_sigma > 0) {
    noise_.create(k.height, k.width);
    rng_.fill(noise_, cv::RNG::NORMAL, 0.0, p_.noise_sigma);
    accum_ += noise_;
  }
  return accum_;
}

void PerturbedView::render(const PoseSample& sample, cv::Mat& out) {
  const cv::Mat1f& r = radiance(sample);
  const core::Intrinsics& k = renderer_->intrinsics();
  if (out.rows != k.height || out.cols != k.width || out.type() != CV_8UC1) out.create(k.height, k.width, CV_8UC1);
  r.convertTo(out, CV_8U);
}

void PerturbedView::renderColour(const PoseSample& sample, cv::Mat& out) {
  const cv::Mat1f& r = radiance(sample);
  renderer_->tintLast(r, colour_);
  const core::Intrinsics& k = renderer_->intrinsics();
  if (out.rows != k.height || out.cols != k.width || out.type() != CV_8UC3) out.create(k.height, k.width, CV_8UC3);
  colour_.convertTo(out, CV_8U);
}

}  // namespace linenav::sim
