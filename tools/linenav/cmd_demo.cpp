// `linenav demo` (what `make demo` runs): teach a path in the simulated world, build the map
// online from the rendered teach frames, repeat the path from an offset start with the loop
// closed through linenav::Navigator, print the figures and write a top-view PNG.
#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "command.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::tools {

namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string world = "corridor";
  bool json = false;
  std::string keep;
  std::string plot;
  std::string save_map;
  double teach_fps = 6.0;
  double fps = 10.0;
  double lateral = 0.25;
  double heading_deg = 8.0;
  double start_along = 3.0;
  double gain = 1.0;
  double blur = 0.0;
  double noise = 0.0;
  int people = 0;
  bool furniture = false;
};

// The teach run as a recording (DESIGN.md, "Data on disk"): frames/NNNNNN.png, index.csv,
// then recording.yaml last.
class RecordingWriter {
 public:
  RecordingWriter(fs::path dir, const core::Intrinsics& K, std::string world)
      : dir_(std::move(dir)), K_(K), world_(std::move(world)) {
    fs::create_directories(dir_ / "frames");
    index_.open(dir_ / "index.csv");
    if (!index_) throw std::runtime_error((dir_ / "index.csv").string() + ": cannot create");
    index_ << "frame,capture_time_ns,odom_x,odom_y,odom_theta,v,omega,gt_x,gt_y,gt_theta\n";
  }
  void add(int frame, double t, const core::Pose2& p, core::VelocityCommand cmd, const cv::Mat& gray) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", frame);
    if (!cv::imwrite((dir_ / "frames" / name).string(), gray)) {
      throw std::runtime_error((dir_ / "frames" / name).string() + ": cannot write");
    }
    char row[256];
    std::snprintf(row, sizeof row, "%d,%lld,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", frame,
                  static_cast<long long>(std::llround(t * 1e9)), p.x, p.y, p.theta, cmd.v, cmd.omega, p.x, p.y, p.theta);
    index_ << row;
    ++frames_;
  }
  void finish() {
    index_.close();
    std::ofstream y(dir_ / "recording.yaml");
    y << "source: sim:" << world_ << "\nworld: " << world_ << "\nframes: " << frames_ << "\nresolution: {width: "
      << K_.width << ", height: " << K_.height << "}\nintrinsics: {width: " << K_.width << ", height: " << K_.height
      << ", fx: " << K_.fx << ", fy: " << K_.fy << ", cx: " << K_.cx << ", cy: " << K_.cy << "}\n";
  }

 private:
  fs::path dir_;
  core::Intrinsics K_;
  std::string world_;
  std::ofstream index_;
  int frames_ = 0;
};

int runDemo(const DemoArgs& a) {
  const sim::WorldDesc world = sim::loadWorld(sim::findWorld(a.world));
  const sim::Scene scene = sim::buildScene(world);
  const core::Intrinsics K = sim::defaultIntrinsics();
  const sim::CameraMount mount;
  const bool quiet = a.json;

  sim_loop::TeachOptions teach;
  teach.fps = a.teach_fps;
  teach.builder.source = "sim:" + a.world;
  std::optional<RecordingWriter> recording;
  if (!a.keep.empty()) {
    recording.emplace(a.keep, K, a.world);
    teach.on_frame = [&](int frame, double t, const core::Pose2& p, core::VelocityCommand cmd, const cv::Mat& gray) {
      recording->add(frame, t, p, cmd, gray);
    };
  }
  if (!quiet) {
    std::printf("linenav demo: %s (%s)\n", world.name.c_str(), world.description.c_str());
    teach.on_progress = [](int frame, double along, double length) {
      if (frame % 50 == 0) {
        std::fprintf(stderr, "\r  teach: %5.1f / %.1f m, %d frames", along, length, frame + 1);
        std::fflush(stderr);
      }
    };
  }
  const sim_loop::TeachResult taught = sim_loop::teach(scene, K, mount, teach);
  if (recording) recording->finish();
  if (!a.save_map.empty()) map::saveMap(taught.map, a.save_map);
  if (!quiet) {
    std::fprintf(stderr, "\n");
    std::printf("teach: %d frames at %.0f fps over %.1f m -> %zu key images (%.1f s incl. mapping)%s\n", taught.frames,
                a.teach_fps, taught.length_m, taught.map.size(), taught.seconds,
                taught.collision ? (" TOUCHED " + taught.collision->what).c_str() : "");
    std::printf("       (paper: 1208 images -> 45 key images over 32 m of corridor)\n");
  }

  const sim::Path reference = sim_loop::referencePath(taught.trajectory);
  sim_loop::RepeatOptions rep;
  rep.start = sim_loop::offsetStart(reference, a.start_along, a.lateral, a.heading_deg * std::numbers::pi / 180.0);
  rep.fps = a.fps;
  rep.perturb.gain = a.gain;
  rep.perturb.blur_px = a.blur;
  rep.perturb.noise_sigma = a.noise;
  rep.perturb.people = a.people;
  if (!quiet) {
    rep.on_step = [](const NavStep& s, const core::Pose2&, double t) {
      if (s.diag.frame % 20 == 0) {
        std::fprintf(stderr, "\r  repeat: t %6.1f s, %-12s I_N %3d, v %.3f, omega %+.3f", t, toString(s.diag.state),
                     s.diag.I_N, s.command.v, s.command.omega);
        std::fflush(stderr);
      }
    };
  }
  const sim::Scene repeat_scene = a.furniture ? sim::buildScene(sim_loop::moveFurniture(world, 0.3, 0.2)) : scene;
  const sim_loop::RepeatResult r = sim_loop::repeat(repeat_scene, K, mount, taught.map, reference, rep);
  const std::string plot = a.plot.empty() ? "demo_" + a.world + ".png" : a.plot;
  sim_loop::plotTopView(repeat_scene, taught.map, taught.trajectory, r.trajectory, plot);

  if (a.json) {
    nlohmann::json j;
    j["world"] = a.world;
    j["frames"] = r.frames;
    j["teach_frames"] = taught.frames;
    j["key_images"] = taught.map.size();
    j["completed"] = r.completed;
    j["collided"] = r.collision.has_value();
    j["converge_m"] = r.converge_m ? nlohmann::json(*r.converge_m) : nlohmann::json(nullptr);
    j["lateral_dev_mean_m"] = r.lateral_mean_m;
    j["lateral_dev_rms_m"] = r.lateral_rms_m;
    j["lateral_dev_max_m"] = r.lateral_max_m;
    j["remaining_m"] = r.remaining_m;
    j["rate_hz"] = r.rate_hz;
    j["plot"] = plot;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::fprintf(stderr, "\n");
    std::printf("repeat: start %.2f m lateral, %.0f deg heading, %.1f m along; %d frames at %.0f fps\n", a.lateral,
                a.heading_deg, a.start_along, r.frames, a.fps);
    std::printf("  key image switches %d, lost %d time(s), final state %s\n", r.switches, r.lost_events,
                r.end_state.c_str());
    if (r.converge_m) {
      std::printf("  convergence: lateral error < 5 cm after %.2f m\n", *r.converge_m);
    } else {
      std::printf("  convergence: lateral error never < 5 cm\n");
    }
    std::printf("  lateral deviation after the first 3 m: mean %.3f m, RMS %.3f m, max %.3f m\n", r.lateral_mean_m,
                r.lateral_rms_m, r.lateral_max_m);
    std::printf("  completed: %s (stopped %.2f m before the end of the taught path, drove %.1f m)\n",
                r.completed ? "yes" : "no", r.remaining_m, r.distance_m);
    std::printf("  collision: %s\n", r.collision ? r.collision->what.c_str() : "none");
    std::printf("  processing rate: %.1f frames/s (Navigator incl. line extraction; rendering %.1f ms/frame)\n",
                r.rate_hz, r.frames > 0 ? 1e3 * r.render_seconds / r.frames : 0.0);
    std::printf("  top view: %s\n", plot.c_str());
  }
  return r.completed && !r.collision ? 0 : 1;
}

}  // namespace

void register_demo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "Teach, map and repeat a path in the simulated world");
  static DemoArgs a;
  cmd->add_option("--world", a.world, "world name or file (corridor, room)")->capture_default_str();
  cmd->add_flag("--json", a.json, "print the figures as one JSON object");
  cmd->add_option("--keep", a.keep, "keep the teach run as a recording in this directory");
  cmd->add_option("--plot", a.plot, "top-view PNG (default demo_WORLD.png)");
  cmd->add_option("--save-map", a.save_map, "also save the map to this directory");
  cmd->add_option("--teach-fps", a.teach_fps, "teach camera rate")->capture_default_str()->check(CLI::Range(1.0, 60.0));
  cmd->add_option("--fps", a.fps, "repeat camera rate")->capture_default_str()->check(CLI::Range(1.0, 60.0));
  cmd->add_option("--lateral", a.lateral, "start offset to the left of the taught path, m")->capture_default_str();
  cmd->add_option("--heading", a.heading_deg, "start heading offset, deg")->capture_default_str();
  cmd->add_option("--start-along", a.start_along, "start this far along the taught path, m")->capture_default_str();
  cmd->add_option("--gain", a.gain, "repeat exposure factor (0.7..1.3 = +-30 %)")->capture_default_str();
  cmd->add_option("--blur", a.blur, "repeat motion blur, px")->capture_default_str();
  cmd->add_option("--noise", a.noise, "repeat sensor noise sigma, grey levels")->capture_default_str();
  cmd->add_option("--people", a.people, "people crossing during the repeat")->capture_default_str();
  cmd->add_flag("--furniture", a.furniture, "move the furniture between teach and repeat");
  cmd->callback([] {
    const int rc = runDemo(a);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
