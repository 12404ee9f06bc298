// SPDX-License-Identifier: MIT
// `linenav sim view|plot|record|generate`: look at the simulated world, record teach runs in
// it, and write generated worlds.
//   linenav sim view --world corridor --pose X,Y,THETA --out view.png
//   linenav sim plot --world corridor --out top.png [--recording DIR]
//   linenav sim record --world corridor --out DIR [--seed N] [--frames N] [--rate HZ] [--perturb LIST]
//                      [--person [--person-seed N]]
//   linenav sim generate --seed N [--short] --out world.yaml [--plot top.png]
// Every --world also takes a generated world's address, gen:SEED or gen:SEED:short.
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/sim/camera/sim_camera.hpp"
#include "linenav/drivers/sim/perturb.hpp"
#include "linenav/drivers/sim/plot.hpp"
#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/teach.hpp"
#include "linenav/drivers/sim/world.hpp"
#include "linenav/drivers/sim/world_gen.hpp"

namespace linenav::tools {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct CameraArgs {
  double height = 0.5;
  double delta = 0.13;
  double tilt_deg = 0.0;
  double fx = 500.0;
  [[nodiscard]] sim::CameraMount mount() const { return {height, delta, tilt_deg * kDeg}; }
  [[nodiscard]] core::Intrinsics intrinsics() const {
    core::Intrinsics k = sim::defaultIntrinsics();
    k.fx = k.fy = fx;
    return k;
  }
};

void addCameraOptions(CLI::App* cmd, CameraArgs& c) {
  cmd->add_option("--camera-height", c.height, "camera height above the floor, m")->capture_default_str();
  cmd->add_option("--delta", c.delta, "camera offset ahead of the rotation centre, m")->capture_default_str();
  cmd->add_option("--tilt-deg", c.tilt_deg, "camera pitch, degrees, positive up")->capture_default_str();
  cmd->add_option("--fx", c.fx, "focal length in pixels (fx = fy; 640x480, centred)")->capture_default_str();
}

struct ViewArgs {
  std::string world = "corridor";
  std::string pose = "0,0,0";
  std::string out = "view.png";
  std::string perturb;
  std::uint64_t seed = 1;
  double time_s = 0.0;
  bool colour = false;
  bool json = false;
  CameraArgs camera;
};

struct PlotArgs {
  std::string world = "corridor";
  std::string out = "top.png";
  std::string recording;
  double scale = 40.0;
  bool json = false;
};

struct RecordArgs {
  std::string world = "corridor";
  std::string out;
  std::uint64_t seed = 1;
  int frames = 0;
  double rate = 10.0;
  std::string perturb;
  double slip_v = 0.0;
  double slip_omega = 0.0;
  double sigma_v = 0.0;
  double sigma_omega = 0.0;
  bool json = false;
  bool person = false;
  std::uint64_t person_seed = 1;
  CameraArgs camera;
};

struct GenerateArgs {
  std::uint64_t seed = 1;
  bool short_world = false;
  std::string out;
  std::string plot;
};

core::Pose2 parsePose(const std::string& text) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::invalid_argument("--pose '" + text + "': expected X,Y,THETA (metres, metres, radians)");
    }
  }
  if (v.size() != 3) throw std::invalid_argument("--pose '" + text + "': expected X,Y,THETA (three numbers)");
  return {v[0], v[1], v[2]};
}

int runView(const ViewArgs& args) {
  const sim::WorldDesc world = sim::loadWorld(sim::findWorld(args.world));
  sim::PerturbedView view(world, sim::parsePerturbations(args.perturb, args.seed), args.camera.intrinsics(),
                          args.camera.mount());
  const core::Pose2 pose = parsePose(args.pose);
  cv::Mat image;
  if (args.colour) {
    view.renderColour({pose, {}, pose, args.time_s}, image);
  } else {
    view.render({pose, {}, pose, args.time_s}, image);
  }
  if (!cv::imwrite(args.out, image)) {
    std::fprintf(stderr, "linenav sim view: cannot write %s\n", args.out.c_str());
    return 1;
  }
  const auto hit = sim::checkCollision(view.scene(), pose);
  if (args.json) {
    printJson({{"out", args.out},
               {"width", image.cols},
               {"height", image.rows},
               {"colour", args.colour},
               {"world", world.name},
               {"pose", toJson(pose)},
               {"collision", hit ? nlohmann::json(hit->what) : nlohmann::json(nullptr)}});
    return 0;
  }
  std::printf("wrote %s (%dx%d %s, world %s, pose %.3f,%.3f,%.3f)\n", args.out.c_str(), image.cols, image.rows,
              args.colour ? "colour" : "gray", world.name.c_str(), pose.x, pose.y, pose.theta);
  if (hit) std::printf("note: a robot at this pose would touch %s\n", hit->what.c_str());
  return 0;
}

int runPlot(const PlotArgs& args) {
  const sim::Scene scene = sim::buildScene(sim::loadWorld(sim::findWorld(args.world)));
  sim::TopView top(scene, args.scale);
  std::size_t recorded = 0;
  if (!args.recording.empty()) {
    const camera::RecordingReader rec(args.recording);
    std::vector<core::Pose2> truth, odom;
    for (const camera::RecordingRow& r : rec.rows()) {
      odom.push_back(r.odometry);
      if (r.ground_truth) truth.push_back(*r.ground_truth);
    }
    recorded = rec.size();
    top.drawPath(odom, cv::Scalar(0, 0, 220), 1);
    top.drawPath(truth, cv::Scalar(0, 160, 0), 2);
    top.label("recording " + args.recording + ": green ground truth, red odometry (" + std::to_string(rec.size()) +
                  " frames)",
              1, cv::Scalar(0, 0, 0));
  }
  if (!cv::imwrite(args.out, top.image())) {
    std::fprintf(stderr, "linenav sim plot: cannot write %s\n", args.out.c_str());
    return 1;
  }
  if (args.json) {
    printJson({{"out", args.out},
               {"width", top.image().cols},
               {"height", top.image().rows},
               {"world", scene.name},
               {"path_m", scene.path.length()},
               {"recording", args.recording.empty() ? nlohmann::json(nullptr) : nlohmann::json(args.recording)},
               {"recording_frames", recorded}});
    return 0;
  }
  std::printf("wrote %s (%dx%d, world %s, centre line %.1f m)\n", args.out.c_str(), top.image().cols,
              top.image().rows, scene.name.c_str(), scene.path.length());
  return 0;
}

int runRecord(const RecordArgs& args) {
  if (args.out.empty()) throw std::invalid_argument("--out DIR is required");
  if (!(args.rate > 0.0 && args.rate <= 100.0)) throw std::invalid_argument("--rate must be in (0, 100] Hz");
  sim::TeachRecording spec;
  spec.dir = args.out;
  spec.world = args.world;
  spec.perturb = args.perturb;
  spec.intrinsics = args.camera.intrinsics();
  spec.mount = args.camera.mount();
  spec.teach.rate_hz = args.rate;
  spec.teach.seed = args.seed;
  spec.teach.max_frames = args.frames;
  spec.teach.odometry = {args.slip_v, args.slip_omega, args.sigma_v, args.sigma_omega};
  if (args.person) {
    sim::PersonTeach person;
    person.seed = args.person_seed;
    spec.teach.person = person;
  }
  Progress progress("sim record", args.frames > 0 ? args.frames : 0, "frames");
  spec.progress = [&progress](std::int64_t frames, double t) {
    progress.update(static_cast<double>(frames), std::to_string(static_cast<long long>(t)) + " s simulated");
  };
  const sim::TeachRecordingResult r = sim::recordTeachRun(spec);
  progress.finish();
  const sim::TeachResult& result = r.run;
  if (result.collision) {
    std::fprintf(stderr,
                 "linenav sim record: FAILED: the robot touched %s at (%.2f, %.2f) after %.1f s; %s left incomplete "
                 "(no recording.yaml)\n",
                 result.collision->what.c_str(), result.final_pose.x, result.final_pose.y, result.time_s,
                 args.out.c_str());
    return kExitFailure;
  }
  if (result.timed_out) {
    std::fprintf(stderr, "linenav sim record: FAILED: did not reach the end of the path in %.0f s; %s left incomplete\n",
                 result.time_s, args.out.c_str());
    return kExitFailure;
  }
  const double drift = std::hypot(result.final_odometry.x - result.final_pose.x, result.final_odometry.y - result.final_pose.y);
  if (args.json) {
    printJson({{"recording", args.out},
               {"frames", r.frames},
               {"completed", result.completed},
               {"simulated_s", result.time_s},
               {"distance_m", result.distance},
               {"max_lateral_m", result.max_lateral},
               {"odometry_drift_m", drift}});
    return 0;
  }
  std::printf(
      "recorded %lld frames to %s: %s, %.1f s simulated, %.2f m driven, max %.3f m off the centre line, odometry drift "
      "%.3f m\n",
      static_cast<long long>(r.frames), args.out.c_str(), result.completed ? "path completed" : "stopped early",
      result.time_s, result.distance, result.max_lateral, drift);
  return 0;
}

int runGenerate(const GenerateArgs& args) {
  if (args.out.empty()) throw std::invalid_argument("--out FILE is required");
  sim::GenOptions g;
  g.seed = args.seed;
  g.short_world = args.short_world;
  const sim::WorldDesc world = sim::generateWorld(g);
  const std::string yaml = "# " + world.description + "; " + world.features +
                           "\n# Written by `linenav sim generate --seed " + std::to_string(args.seed) +
                           (args.short_world ? " --short" : "") + "`; the same world is " + sim::genAddress(g) + ".\n" +
                           sim::worldToYaml(world);
  // Whole or not at all: a temporary file renamed into place.
  const std::string tmp = args.out + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << yaml;
    f.flush();
    if (!f) throw std::runtime_error(tmp + ": cannot write the world file");
  }
  std::filesystem::rename(tmp, args.out);
  const sim::Scene scene = sim::buildScene(world);
  std::printf(
      "wrote %s: %s (%s)\n  features: %s\n  centre line %.1f m, %zu walls, %zu boxes, %zu lights, %zu lighting zones\n",
      args.out.c_str(), sim::genAddress(g).c_str(), world.description.c_str(), world.features.c_str(),
      scene.path.length(), world.walls.size(), world.boxes.size(), world.lights.size(), world.lighting.size());
  for (const sim::RouteDesc& r : world.routes) {
    std::printf("  route %s: %zu waypoints, %.1f m\n", r.name.c_str(), r.waypoints.size(),
                sim::Path(r.waypoints).length());
  }
  if (!args.plot.empty()) {
    sim::TopView top(scene, 40.0);
    top.label(sim::genAddress(g) + ": " + world.features, 1, cv::Scalar(0, 0, 0));
    if (!cv::imwrite(args.plot, top.image())) throw std::runtime_error(args.plot + ": cannot write the PNG");
    std::printf("  top view: %s\n", args.plot.c_str());
  }
  return 0;
}

template <typename Args>
void guarded(int (*fn)(const Args&), const Args& args) {
  int rc = 1;
  try {
    rc = fn(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav sim: %s\n", e.what());
    rc = 1;
  }
  if (rc != 0) exitWith(rc);
}

}  // namespace

void register_sim(CLI::App& app) {
  CLI::App& group = commandGroup(app, "sim", "The simulated world: views, plots and recordings");

  static ViewArgs view;
  CLI::App* v = group.add_subcommand("view", "Render the camera view at one robot pose to a PNG");
  v->add_option("--world", view.world, "world name (conf/worlds/NAME.yaml), file or gen:SEED[:short]")
      ->capture_default_str();
  v->add_option("--pose", view.pose, "robot pose X,Y,THETA (m, m, rad)")->capture_default_str();
  v->add_option("--out", view.out, "output PNG")->capture_default_str();
  v->add_option("--perturb", view.perturb, "perturbations, e.g. noise=3,dead_light=2,people=2 (see perturb.hpp)");
  v->add_option("--seed", view.seed, "seed of the perturbations")->capture_default_str();
  v->add_option("--time", view.time_s, "simulated time, s (moves people, exposure drift)")->capture_default_str();
  v->add_flag("--colour", view.colour, "colour (BGR) instead of gray");
  addJsonFlag(v, view.json);
  addCameraOptions(v, view.camera);
  v->callback([] { guarded(runView, view); });

  static PlotArgs plot;
  CLI::App* p = group.add_subcommand("plot", "Draw the world's top view (and a recording's path) to a PNG");
  p->add_option("--world", plot.world, "world name or file")->capture_default_str();
  p->add_option("--out", plot.out, "output PNG")->capture_default_str();
  p->add_option("--recording", plot.recording, "overlay this recording's ground truth and odometry");
  p->add_option("--scale", plot.scale, "pixels per metre")->capture_default_str();
  addJsonFlag(p, plot.json);
  p->callback([] { guarded(runPlot, plot); });

  static RecordArgs rec;
  CLI::App* r = group.add_subcommand("record", "Drive the world's centre line (teach run) and record it");
  r->add_option("--world", rec.world, "world name or file")->capture_default_str();
  r->add_option("--out", rec.out, "recording directory (must not hold a recording)")->required();
  r->add_option("--seed", rec.seed, "seed of odometry noise and perturbations")->capture_default_str();
  r->add_option("--frames", rec.frames, "stop after N frames (0 = the whole path)")->capture_default_str();
  r->add_option("--rate", rec.rate, "frames per second of simulated time")->capture_default_str();
  r->add_option("--perturb", rec.perturb, "perturbations, e.g. noise=3,blur=0.03,people=2,doors=toggle");
  r->add_option("--slip-v", rec.slip_v, "odometry: fractional error of measured speed")->capture_default_str();
  r->add_option("--slip-omega", rec.slip_omega, "odometry: fractional error of measured yaw rate")->capture_default_str();
  r->add_option("--noise-v", rec.sigma_v, "odometry: white noise on speed, m/s")->capture_default_str();
  r->add_option("--noise-omega", rec.sigma_omega, "odometry: white noise on yaw rate, rad/s")->capture_default_str();
  addJsonFlag(r, rec.json);
  r->add_flag("--person", rec.person,
              "drive like a person: slow-downs to 0.02 m/s, stops, pauses and back-and-forth in turns and at the end");
  r->add_option("--person-seed", rec.person_seed, "seed of the person's slow-downs, stops and jiggles")
      ->capture_default_str();
  addCameraOptions(r, rec.camera);
  r->callback([] { guarded(runRecord, rec); });

  static GenerateArgs gen;
  CLI::App* g = group.add_subcommand("generate", "Write a generated world (the world gen:SEED) as a world file");
  g->add_option("--seed", gen.seed, "seed of the world")->capture_default_str();
  g->add_flag("--short", gen.short_world, "a short world (9-16 m of path; gen:SEED:short)");
  g->add_option("--out", gen.out, "world file to write (YAML)")->required();
  g->add_option("--plot", gen.plot, "also draw its top view to this PNG");
  g->callback([] { guarded(runGenerate, gen); });
}

}  // namespace linenav::tools
