// `linenav sim view|plot|record`: look at the simulated world and record teach runs in it.
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::tools {

namespace {

struct ViewArgs {
  std::string world = "corridor";
  std::string pose = "0,0,0";
  std::string out = "view.png";
  double height = 0.5;
  double delta = 0.13;
  double tilt_deg = 0.0;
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
      throw CLI::ValidationError("--pose", "'" + text + "': expected X,Y,THETA (metres, metres, radians)");
    }
  }
  if (v.size() != 3) throw CLI::ValidationError("--pose", "'" + text + "': expected X,Y,THETA (three numbers)");
  return {v[0], v[1], v[2]};
}

int runView(const ViewArgs& args) {
  const sim::WorldDesc world = sim::loadWorld(sim::findWorld(args.world));
  sim::CameraMount mount{args.height, args.delta, args.tilt_deg * M_PI / 180.0};
  sim::Renderer renderer(sim::buildScene(world), sim::defaultIntrinsics(), mount);
  cv::Mat image;
  renderer.render(parsePose(args.pose), image);
  if (!cv::imwrite(args.out, image)) {
    std::fprintf(stderr, "linenav sim view: cannot write %s\n", args.out.c_str());
    return 1;
  }
  std::printf("wrote %s (%dx%d, world %s)\n", args.out.c_str(), image.cols, image.rows, world.name.c_str());
  return 0;
}

void guarded(int (*fn)(const ViewArgs&), const ViewArgs& args) {
  int rc = 1;
  try {
    rc = fn(args);
  } catch (const CLI::Error&) {
    throw;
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
  v->add_option("--world", view.world, "world name (conf/worlds/NAME.yaml) or file")->capture_default_str();
  v->add_option("--pose", view.pose, "robot pose X,Y,THETA (m, m, rad)")->capture_default_str();
  v->add_option("--out", view.out, "output PNG")->capture_default_str();
  v->add_option("--camera-height", view.height, "camera height above the floor, m")->capture_default_str();
  v->add_option("--delta", view.delta, "camera offset ahead of the rotation centre, m")->capture_default_str();
  v->add_option("--tilt-deg", view.tilt_deg, "camera pitch, degrees, positive up")->capture_default_str();
  v->callback([] { guarded(runView, view); });
}

}  // namespace linenav::tools
