// SPDX-License-Identifier: MIT
// `linenav demo` (what `make demo` runs): teach a path in the simulated world, build the map
// online from the rendered teach frames, repeat the path from an offset start with the loop
// closed through linenav::Navigator, print the figures and write a top-view PNG.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "command.hpp"
#include "linenav/core/profile.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::tools {

namespace {

namespace fs = std::filesystem;

// What the teach's map builder and the repeat's Navigator start from: the built-in defaults,
// or with --paper the paper profile's (core/profile.hpp). The options below that mirror one of
// their values take it as their default.
struct DemoBase {
  NavigatorOptions navigator = sim_loop::repeatNavigatorOptions();
  map::MapBuilderOptions builder = sim_loop::TeachOptions{}.builder;
};
DemoBase& base() {
  static DemoBase b;
  return b;
}

struct DemoArgs {
  std::string world = "corridor";
  bool json = false;
  std::string keep;
  std::string plot;
  std::string save_map;
  std::string trace;  // prefix of per-frame CSV traces (teach and repeat)
  std::string probe;  // CSV of the open-loop probe on the taught path (instead of a repeat)
  double probe_lateral = 0.05;
  double probe_heading_deg = 1.0;
  double teach_fps = 6.0;
  double fps = 20.0;
  double lateral = 0.25;
  double heading_deg = 8.0;
  double start_along = 2.0;
  std::string perturb;  // sim::parsePerturbations list, applied to the repeat only
  std::uint64_t seed = 1;  // of the perturbations' random draws (people, noise)
  double lambda = base().navigator.control.lambda;
  int min_three_view = base().builder.selector.min_three_view_matches;
  double turn_omega = base().navigator.control.turn_omega;
  double v_turn = base().navigator.control.v_turn;
  double h1 = base().navigator.control.h1;
  double lateral_gain = base().navigator.control.lateral_gain;
  double degenerate_decay_s = base().navigator.degenerate_decay_s;
  double outlier_k = base().navigator.control.outlier_k;
  int min_three_view_lines = base().navigator.control.min_three_view_lines;
  double two_view_h2 = base().navigator.control.two_view_h2;
  double bridge_rad = base().navigator.navigation.bridge_rad;
  bool end_approach = base().navigator.navigation.end_approach;
  double end_slow_m = base().navigator.navigation.end_slow_m;
  double end_speed = base().navigator.navigation.end_speed;
  double ambiguity_ratio = base().navigator.navigation.ambiguity_ratio;
  int switch_trial_frames = base().navigator.navigation.switch_trial_frames;
  bool paper = false;  // --paper
};

NavigatorOptions navigatorOptions(const DemoArgs& a) {
  NavigatorOptions o = base().navigator;
  o.control.lambda = a.lambda;
  o.control.turn_omega = a.turn_omega;
  o.control.v_turn = a.v_turn;
  o.control.h1 = a.h1;
  o.control.h2 = 1.0 - a.h1;
  o.control.lateral_gain = a.lateral_gain;
  o.degenerate_decay_s = a.degenerate_decay_s;
  o.control.outlier_k = a.outlier_k;
  o.control.min_three_view_lines = a.min_three_view_lines;
  o.control.two_view_h2 = a.two_view_h2;
  o.navigation.bridge_rad = a.bridge_rad;
  o.navigation.end_approach = a.end_approach;
  o.navigation.end_slow_m = a.end_slow_m;
  o.navigation.end_speed = a.end_speed;
  o.navigation.ambiguity_ratio = a.ambiguity_ratio;
  o.navigation.switch_trial_frames = a.switch_trial_frames;
  return o;
}

// Where the taught path turns, per teach frame: its along-path position and its curvature
// d theta / d s over +-0.1 m of arc (> 0 turning left).
struct TaughtTurns {
  std::vector<double> along;
  std::vector<double> curvature;

  TaughtTurns(const std::vector<core::Pose2>& taught, const sim::Path& reference) {
    std::vector<double> s(taught.size(), 0.0);
    for (std::size_t i = 1; i < taught.size(); ++i) {
      s[i] = s[i - 1] + std::hypot(taught[i].x - taught[i - 1].x, taught[i].y - taught[i - 1].y);
    }
    for (std::size_t i = 0; i < taught.size(); ++i) {
      along.push_back(reference.project({taught[i].x, taught[i].y}).along);
      std::size_t a = i;
      std::size_t b = i;
      while (a > 0 && s[i] - s[a] < 0.1) --a;
      while (b + 1 < taught.size() && s[b] - s[i] < 0.1) ++b;
      const double ds = s[b] - s[a];
      curvature.push_back(ds > 0.05 ? core::wrapAngle(taught[b].theta - taught[a].theta) / ds : 0.0);
    }
  }
  // The teach frame nearest `s` along the reference.
  [[nodiscard]] std::size_t nearest(double s) const {
    std::size_t best = 0;
    for (std::size_t i = 1; i < along.size(); ++i) {
      if (std::abs(along[i] - s) < std::abs(along[best] - s)) best = i;
    }
    return best;
  }
};

// Turning against the taught turn: where the taught path turns by more than 0.2 rad/m, a
// command of more than 0.02 rad/s the other way (beyond noise), while the robot has not
// turned more than 0.05 rad further than the taught heading there (then turning back is the
// right command; "opposite" counts those frames too).
constexpr double kTurningRadPerM = 0.2;
constexpr double kWrongOmega = 0.02;
constexpr double kAheadRad = 0.05;

// The open-loop probe (sim_loop::probeTaught): the law along the taught path, and shifted by
// probe_lateral and turned by probe_heading_deg, one CSV row per teach frame and a summary
// over the straight parts (more than 1.5 m from a corner) of the frames where the three
// probes used the same I_N: mean error and omega on the path (the bias), the sensitivities
// b = d error / d y and a = d error / d psi, and y_ss = -bias / b, the lateral offset where a
// robot driving straight (psi = 0) sees zero error; the same for the whole omega (with the
// lateral term): omega_per_m = d omega / d y and y_ss_omega_m.
int runProbe(const DemoArgs& a, const sim::WorldDesc& world, const core::Intrinsics& K, const sim::CameraMount& mount,
             const sim_loop::TeachResult& taught, const sim::Path& reference) {
  // The law's figures at each taught frame, when the navigator was navigating with a law.
  struct Row {
    bool ok = false;
    NavDiagnostics d;
  };
  const std::size_t n = taught.trajectory.size();
  std::vector<std::vector<Row>> rows(3, std::vector<Row>(n));
  const double dy = a.probe_lateral;
  const double dpsi = a.probe_heading_deg * std::numbers::pi / 180.0;
  const double shifts[3][2] = {{0.0, 0.0}, {dy, 0.0}, {0.0, dpsi}};
  for (int k = 0; k < 3; ++k) {
    sim_loop::ProbeOptions po;
    po.lateral = shifts[k][0];
    po.heading = shifts[k][1];
    po.fps = a.teach_fps;
    po.navigator = navigatorOptions(a);
    po.on_step = [&, k](const NavStep& s, const core::Pose2&, int i) {
      const NavDiagnostics& d = s.diag;
      Row& r = rows[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)];
      r.ok = d.state == NavState::navigating &&
             (d.ibvs == control::IbvsStatus::ok || d.ibvs == control::IbvsStatus::guarded);
      r.d = d;
    };
    (void)sim_loop::probeTaught(world, K, mount, taught.map, taught.trajectory, po);
  }
  const sim::Scene scene = sim::buildScene(world);
  std::ofstream csv(a.probe);
  if (!csv) throw std::runtime_error(a.probe + ": cannot write the probe CSV");
  csv << "frame,along,to_corner,I_N,lines,three_view,X_a,X_N,X_NN,J_a,error,omega,error_y,error_psi,b,a,y_ss,lateral_"
         "lines,e_lat,e_lat_y,e_lat_psi\n";
  double sum_e = 0.0, sum_w = 0.0, sum_b = 0.0, sum_a = 0.0, sum_abs_e = 0.0, sum_wy = 0.0;
  int m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Row& r0 = rows[0][i];
    const Row& ry = rows[1][i];
    const Row& rp = rows[2][i];
    if (!r0.ok) continue;
    const core::Pose2& p = taught.trajectory[i];
    const double along = reference.project({p.x, p.y}).along;
    const double corner = scene.path.distanceToCorner(scene.path.project({p.x, p.y}).along);
    const bool same = ry.ok && rp.ok && ry.d.I_N == r0.d.I_N && rp.d.I_N == r0.d.I_N;
    const double b = same ? (ry.d.error - r0.d.error) / dy : 0.0;
    const double sa = same ? (rp.d.error - r0.d.error) / dpsi : 0.0;
    csv << i << ',' << along << ',' << corner << ',' << r0.d.I_N << ',' << r0.d.control_lines << ',' << r0.d.three_view
        << ',' << r0.d.X_a << ',' << r0.d.X_N << ',' << r0.d.X_NN << ',' << r0.d.J_a << ',' << r0.d.error << ','
        << r0.d.omega_law << ',' << (same ? ry.d.error : 0.0) << ',' << (same ? rp.d.error : 0.0) << ',' << b << ','
        << sa << ',' << (same && b != 0.0 ? -r0.d.error / b : 0.0) << ',' << r0.d.lateral_lines << ',' << r0.d.e_lat
        << ',' << (same ? ry.d.e_lat : 0.0) << ',' << (same ? rp.d.e_lat : 0.0) << '\n';
    if (!same || corner < 1.5) continue;
    sum_e += r0.d.error;
    sum_abs_e += std::abs(r0.d.error);
    sum_w += r0.d.omega_law;
    sum_b += b;
    sum_a += sa;
    sum_wy += (ry.d.omega_law - r0.d.omega_law) / dy;
    ++m;
  }
  nlohmann::json j;
  j["world"] = a.world;
  j["key_images"] = taught.map.size();
  j["straight_frames"] = m;
  if (m > 0) {
    j["bias_error"] = sum_e / m;
    j["mean_abs_error"] = sum_abs_e / m;
    j["bias_omega"] = sum_w / m;
    j["b_per_m"] = sum_b / m;
    j["a_per_rad"] = sum_a / m;
    j["y_ss_m"] = sum_b != 0.0 ? -sum_e / sum_b : 0.0;
    // The whole command (eq. 14 and the lateral term): where omega = 0 at zero heading error.
    j["omega_per_m"] = sum_wy / m;
    j["y_ss_omega_m"] = sum_wy != 0.0 ? -sum_w / sum_wy : 0.0;
  }
  j["csv"] = a.probe;
  std::printf("%s\n", j.dump().c_str());
  return 0;
}

int runDemo(const DemoArgs& a) {
  const sim::WorldDesc world = sim::loadWorld(sim::findWorld(a.world));
  const core::Intrinsics K = sim::defaultIntrinsics();
  const sim::CameraMount mount;
  const bool quiet = a.json;
  const sim::Perturbations perturb = sim::parsePerturbations(a.perturb, a.seed);

  sim_loop::TeachOptions teach;
  teach.fps = a.teach_fps;
  teach.builder = base().builder;
  teach.builder.source = "sim:" + a.world;
  teach.builder.selector.min_three_view_matches = a.min_three_view;
  std::optional<camera::RecordingWriter> recording;
  if (!a.keep.empty()) {
    recording.emplace(a.keep);
    teach.on_frame = [&](const sim::PoseSample& s, const cv::Mat& gray) {
      camera::RecordingRow row;
      row.capture_ns = static_cast<std::int64_t>(std::llround(s.time_s * 1e9));
      row.odometry = s.odometry;
      row.v = s.velocity.v;
      row.omega = s.velocity.omega;
      row.ground_truth = s.pose;
      recording->write(gray, row);
    };
  }
  if (!quiet) {
    std::printf("linenav demo: %s (%s)%s\n", world.name.c_str(), world.description.c_str(),
                a.paper ? ", the paper's method (profile: paper)" : "");
    std::fflush(stdout);
  }
  std::ofstream teach_trace;
  if (!a.trace.empty()) {
    teach_trace.open(a.trace + "_teach.csv");
    if (!teach_trace) throw std::runtime_error(a.trace + "_teach.csv: cannot write the teach trace");
    teach_trace << "t,x,y,theta,checked,tracked,three_view,inliers,inlier_ratio,motion_px,key\n";
    teach.on_mapped = [&](const sim::PoseSample& s, const map::TrackStats& st, std::optional<int> key) {
      teach_trace << s.time_s << ',' << s.pose.x << ',' << s.pose.y << ',' << s.pose.theta << ',' << st.checked << ','
                  << st.tracked << ',' << st.three_view << ',' << st.inliers << ',' << st.inlier_ratio << ','
                  << st.motion_px << ',' << (key ? *key : -1) << '\n';
    };
  }
  // Teach progress: metres along the world's path, and the key images so far.
  const sim::Path teach_path = sim::buildScene(world).path;
  Progress teach_progress("demo teach", teach_path.length(), "m", !quiet);
  if (!quiet) {
    teach.on_mapped = [&teach_progress, &teach_path, traced = teach.on_mapped, keys = 0](
                          const sim::PoseSample& s, const map::TrackStats& st, std::optional<int> key) mutable {
      if (traced) traced(s, st, key);
      if (key) ++keys;
      teach_progress.update(std::max(0.0, teach_path.project({s.pose.x, s.pose.y}).along),
                            std::to_string(keys) + " key images");
    };
  }
  const sim_loop::TeachResult taught = sim_loop::teach(world, K, mount, teach);
  if (recording) {
    camera::RecordingMeta meta;
    meta.intrinsics = K;
    meta.source = "sim:" + a.world;
    meta.world = a.world;
    meta.rate_hz = a.teach_fps;
    meta.camera_height = mount.height;
    meta.camera_delta = mount.delta;
    meta.camera_tilt = mount.tilt;
    recording->finish(meta);
  }
  if (!taught.completed || taught.collision) {
    std::fprintf(stderr, "linenav demo: the teach run did not reach the end of the path%s%s\n",
                 taught.collision ? ": touched " : "", taught.collision ? taught.collision->what.c_str() : "");
    return 1;
  }
  teach_progress.finish(std::to_string(taught.map.size()) + " key images");
  if (!a.save_map.empty()) map::saveMap(taught.map, a.save_map);
  if (!quiet) {
    std::printf("teach: %d frames at %.0f fps over %.1f m -> %zu key images (%.1f s incl. mapping)\n", taught.frames,
                a.teach_fps, taught.length_m, taught.map.size(), taught.seconds);
    if (!a.keep.empty()) std::printf("       recording kept in %s\n", a.keep.c_str());
    std::printf("       (paper: 1208 images -> 45 key images over 32 m of corridor)\n");
  }

  const sim::Path reference = sim_loop::referencePath(taught.trajectory);
  if (!a.probe.empty()) return runProbe(a, world, K, mount, taught, reference);
  sim_loop::RepeatOptions rep;
  rep.start = sim_loop::offsetStart(reference, a.start_along, a.lateral, a.heading_deg * std::numbers::pi / 180.0);
  rep.fps = a.fps;
  rep.perturb = perturb;
  rep.navigator = navigatorOptions(a);
  std::ofstream repeat_trace;
  if (!a.trace.empty()) {
    repeat_trace.open(a.trace + "_repeat.csv");
    if (!repeat_trace) throw std::runtime_error(a.trace + "_repeat.csv: cannot write the repeat trace");
    repeat_trace
        << "t,x,y,theta,lateral,along,state,I_P,I_N,I_NN,lines,n_P_a,n_a_N,n_a_NN,n_a_N_NN,n_P_a_N,decision,"
           "ibvs,control_lines,three_view,X_a,X_N,X_NN,J_a,error,e_lat,lateral_lines,omega_law,v,omega,rejected,two_"
           "view_NN,omega_NN,bridging,bridge_rad,initial_best,initial_matches,phase,reverted,ambiguous,"
           "end_remaining,end_scale,speed_limit\n";
  }
  const bool tracing = !a.trace.empty();
  Progress repeat_progress("demo repeat", reference.length(), "m", !quiet);
  const TaughtTurns turns(taught.trajectory, reference);
  double wrong_run_s = 0.0;
  double wrong_turn_s = 0.0;  // the longest run of frames turning against the taught turn
  double opposite_run_s = 0.0;
  double opposite_turn_s = 0.0;  // the same, corrections of an over-rotation included
  int reverts = 0;
  int bridges_wrong_way = 0;
  EndReason end_reason = EndReason::none;
  {
    rep.on_step = [&, quiet, tracing](const NavStep& s, const core::Pose2& p, double t) {
      const std::size_t i = turns.nearest(reference.project({p.x, p.y}).along);
      const double k = turns.curvature[i];
      const bool opposite =
          std::abs(k) > kTurningRadPerM && s.command.omega * k < 0.0 && std::abs(s.command.omega) > kWrongOmega;
      const bool ahead = core::wrapAngle(p.theta - taught.trajectory[i].theta) * k > kAheadRad * std::abs(k);
      opposite_run_s = opposite ? opposite_run_s + 1.0 / a.fps : 0.0;
      wrong_run_s = opposite && !ahead ? wrong_run_s + 1.0 / a.fps : 0.0;
      opposite_turn_s = std::max(opposite_turn_s, opposite_run_s);
      wrong_turn_s = std::max(wrong_turn_s, wrong_run_s);
      if (s.diag.reverted) ++reverts;
      if (s.diag.bridging && s.diag.bridge_s == 0.0 && s.command.omega * k < 0.0) ++bridges_wrong_way;
      end_reason = s.diag.end_reason;
      if (tracing) {
        const sim::Path::Projection pr = reference.project({p.x, p.y});
        const NavDiagnostics& d = s.diag;
        repeat_trace << t << ',' << p.x << ',' << p.y << ',' << p.theta << ',' << pr.lateral << ',' << pr.along << ','
                     << toString(d.state) << ',' << d.I_P << ',' << d.I_N << ',' << d.I_NN << ',' << d.lines << ','
                     << d.counts.n_P_a << ',' << d.counts.n_a_N << ',' << d.counts.n_a_NN << ',' << d.counts.n_a_N_NN
                     << ',' << d.counts.n_P_a_N << ',' << map::toString(d.decision) << ',' << control::toString(d.ibvs)
                     << ',' << d.control_lines << ',' << d.three_view << ',' << d.X_a << ',' << d.X_N << ',' << d.X_NN
                     << ',' << d.J_a << ',' << d.error << ',' << d.e_lat << ',' << d.lateral_lines << ',' << d.omega_law
                     << ',' << s.command.v << ',' << s.command.omega << ',' << d.rejected_lines << ',' << d.two_view_NN
                     << ',' << d.omega_NN << ',' << d.bridging << ',' << d.bridge_rad << ',' << d.initial_best << ','
                     << d.initial_matches << ',' << toString(d.phase) << ',' << d.reverted << ',' << d.ambiguous << ','
                     << d.end_remaining << ',' << d.end_scale << ',' << d.speed_limit << '\n';
      }
      if (!quiet) {
        char detail[96];
        std::snprintf(detail, sizeof detail, "t %.1f s, %s, I_N %d, v %.3f, omega %+.3f", t, toString(s.diag.state),
                      s.diag.I_N, s.command.v, s.command.omega);
        repeat_progress.update(std::max(0.0, reference.project({p.x, p.y}).along), detail);
      }
    };
  }
  const sim_loop::RepeatResult r = sim_loop::repeat(world, K, mount, taught.map, reference, rep);
  repeat_progress.finish();
  // Where the robot stopped against the taught end, on ground truth.
  const core::Pose2& taught_end = taught.trajectory.back();
  const core::Pose2& stop = r.trajectory.back();
  const double end_error_m = std::hypot(stop.x - taught_end.x, stop.y - taught_end.y);
  const double end_along_m =
      (stop.x - taught_end.x) * std::cos(taught_end.theta) + (stop.y - taught_end.y) * std::sin(taught_end.theta);
  const sim::Scene repeat_scene = sim::buildScene(sim::applyWorldEdits(world, perturb));
  const std::string plot = a.plot.empty() ? "demo_" + a.world + ".png" : a.plot;
  sim_loop::plotTopView(repeat_scene, taught.map, taught.trajectory, r.trajectory, plot);

  if (a.json) {
    nlohmann::json j;
    j["world"] = a.world;
    j["profile"] = a.paper ? "paper" : "default";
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
    j["end_error_m"] = end_error_m;
    j["end_along_m"] = end_along_m;
    j["end_state"] = r.end_state;
    j["end_reason"] = toString(end_reason);
    j["wrong_turn_s"] = wrong_turn_s;
    j["opposite_turn_s"] = opposite_turn_s;
    j["reverts"] = reverts;
    j["lost"] = r.lost_events;
    j["bridges_wrong_way"] = bridges_wrong_way;
    j["rate_hz"] = r.rate_hz;
    j["perturb"] = a.perturb;
    j["plot"] = plot;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("repeat: start %.2f m lateral, %.0f deg heading, %.1f m along; %d frames at %.0f fps%s%s\n", a.lateral,
                a.heading_deg, a.start_along, r.frames, a.fps, a.perturb.empty() ? "" : "; perturbed: ",
                a.perturb.c_str());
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
    std::printf("  end: %s (%s), %.3f m from the taught end (%+.3f m along its heading)\n", r.end_state.c_str(),
                toString(end_reason), end_error_m, end_along_m);
    std::printf(
        "  longest run turning against the taught turn: %.2f s (%.2f s with corrections of an over-rotation); "
        "switches taken back %d\n",
        wrong_turn_s, opposite_turn_s, reverts);
    std::printf("  collision: %s\n", r.collision ? r.collision->what.c_str() : "none");
    std::printf("  processing rate: %.1f frames/s (Navigator incl. line extraction; rendering %.1f ms/frame)\n",
                r.rate_hz, r.frames > 0 ? 1e3 * r.render_seconds / r.frames : 0.0);
    std::printf("  top view: %s\n", plot.c_str());
  }
  return r.completed && !r.collision ? 0 : 1;
}

// An option that shows its default in --help and is refused outside [lo, hi].
template <typename T, typename Bound>
void addBounded(CLI::App* cmd, const std::string& name, T& value, const std::string& what, Bound lo, Bound hi) {
  cmd->add_option(name, value, what)->capture_default_str()->check(CLI::Range(lo, hi));
}

}  // namespace

// --paper: the teach and the repeat start from the paper profile, and so do the defaults of the
// options that mirror its values; the command line is then applied again, so an option given
// with --paper still wins (as a key in a config section wins over `profile: paper`).
void usePaperProfile(DemoArgs& a, CLI::App& cmd) {
  const core::DaemonConfig paper = core::profileBase("paper");
  base().navigator = NavigatorOptions::fromConfig(paper);
  base().builder = map::MapBuilderOptions::fromConfig(paper);
  a = DemoArgs{};
  for (CLI::Option* opt : cmd.get_options()) {
    if (opt->count() > 0) opt->run_callback();
  }
}

void register_demo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "Teach, map and repeat a path in the simulated world");
  static DemoArgs a;
  cmd->add_option("--world", a.world, "world name or file (corridor, room)")->capture_default_str();
  cmd->add_flag("--json", a.json, "print the figures as one JSON object");
  cmd->add_flag("--paper", a.paper,
                "the paper's method: every departure at the paper's value (profile: paper, README); options given "
                "with it still apply");
  cmd->add_option("--keep", a.keep, "keep the teach run as a recording in this directory");
  cmd->add_option("--plot", a.plot, "top-view PNG (default demo_WORLD.png)");
  cmd->add_option("--save-map", a.save_map, "also save the map to this directory");
  cmd->add_option("--trace", a.trace, "write per-frame CSV traces PREFIX_teach.csv and PREFIX_repeat.csv");
  addBounded(cmd, "--teach-fps", a.teach_fps, "teach camera rate", 1.0, 60.0);
  addBounded(cmd, "--fps", a.fps, "repeat camera rate", 1.0, 60.0);
  cmd->add_option("--lateral", a.lateral, "start offset to the left of the taught path, m")->capture_default_str();
  cmd->add_option("--heading", a.heading_deg, "start heading offset, deg")->capture_default_str();
  cmd->add_option("--start-along", a.start_along, "start this far along the taught path, m")->capture_default_str();
  cmd->add_option("--lambda", a.lambda, "IBVS gain of eq. (14)")->capture_default_str()->check(CLI::PositiveNumber);
  addBounded(cmd, "--min-three-view", a.min_three_view, "key image criterion of Sec. II-C: fewer three-view matches",
             13, 1000);
  cmd->add_option("--turn-omega", a.turn_omega, "|omega| above this means turning, rad/s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--v-turn", a.v_turn, "speed while turning, m/s")->capture_default_str()->check(CLI::PositiveNumber);
  addBounded(cmd, "--degenerate-decay", a.degenerate_decay_s,
             "time constant the omega held through a degenerate J_a decays with, s; 0 = held as is", 0.0, 10.0);
  addBounded(cmd, "--lateral-gain", a.lateral_gain, "gain of the lateral term beyond eq. (14), 1/s; 0 = the paper", 0.0,
             20.0);
  addBounded(cmd, "--outlier-k", a.outlier_k,
             "leave out lines whose error is this many robust scales from the majority's; 0 = the paper", 0.0, 100.0);
  addBounded(cmd, "--min-three-view-lines", a.min_three_view_lines,
             "fewer lines matched in I_a, I_N and I_NN: eq. (13) on I_N's matches; 3 = the paper", 3, 1000);
  addBounded(cmd, "--two-view-h2", a.two_view_h2,
             "weight of I_NN's own eq. (13) when the law falls back to two views; 0 = I_N alone", 0.0, 1.0);
  addBounded(cmd, "--bridge-rad", a.bridge_rad,
             "a loss while turning first rotates in place up to this angle, re-localizing; 0 = stop at once", 0.0, 3.2);
  cmd->add_flag("--end-approach,!--no-end-approach", a.end_approach,
                "drive on to the last key image's view and stop there; --no-end-approach = the paper "
                "(stop once I_N is the last key image)");
  addBounded(cmd, "--end-slow", a.end_slow_m,
             "slow down over this much taught distance before the end, m; 0 = the paper", 0.0, 10.0);
  addBounded(cmd, "--end-speed", a.end_speed, "speed of the last centimetres, m/s", 0.005, 1.2);
  addBounded(cmd, "--ambiguity", a.ambiguity_ratio,
             "a match with a look-alike within 1/RATIO of its descriptor distance does not vote; 0 = the paper", 0.0,
             1.0);
  addBounded(cmd, "--switch-trial", a.switch_trial_frames,
             "frames a key image switch stays provisional (taken back if I_N's matches collapse); 0 = the paper", 0,
             100);
  addBounded(cmd, "--h1", a.h1, "weight of X_a - X_N in eq. (14); h2 = 1 - h1", 0.0, 1.0);
  cmd->add_option("--probe", a.probe,
                  "instead of a repeat, probe the law on the taught path (and shifted/turned) into this CSV");
  cmd->add_option("--probe-lateral", a.probe_lateral, "probe's lateral shift, m")->capture_default_str();
  cmd->add_option("--probe-heading", a.probe_heading_deg, "probe's heading shift, deg")->capture_default_str();
  cmd->add_option("--seed", a.seed, "seed of the perturbations (the integration tests use 7)")->capture_default_str();
  cmd->add_option("--perturb", a.perturb,
                  "perturbations of the repeat, e.g. people=3,exposure=1.3,blur=0.03,move=table:0.3:0.2");
  cmd->callback([cmd] {
    if (a.paper) usePaperProfile(a, *cmd);
    const int rc = runDemo(a);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
