// SPDX-License-Identifier: MIT
// Running the deadline profile; see profile_run.hpp.
#include "linenav/pipeline/runtime/profile_run.hpp"

#include <pthread.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "linenav/core/thread.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/camera/replay_camera.hpp"
#include "linenav/drivers/devices/devices.hpp"
#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/sim/camera/sim_camera.hpp"
#include "linenav/drivers/sim/pioneer/sim_bench.hpp"
#include "linenav/drivers/sim/world.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"
#include "linenav/pipeline/runtime/live_view.hpp"
#include "linenav/pipeline/runtime/repeat_pipeline.hpp"
#include "linenav/pipeline/runtime/view_client.hpp"

namespace linenav::pipeline {

namespace {

using namespace std::chrono_literals;

// One command the control stage handed to the driver.
struct CommandCall {
  core::Timestamp entry{};     // Robot::command() called
  core::Timestamp returned{};  // ... returned (the pipeline stamps "sent" right after)
  core::VelocityCommand command;
  double end_to_end_s = -1.0;  // the pipeline's capture -> sent for this command; < 0: unknown
};

// A Robot that forwards everything and logs the control stage's commands with their times,
// so they can be paired with the writes on the wire afterwards. The pipeline records a
// command's end-to-end latency right after command() returns, on the same thread, so the
// next call from that thread reads it back from the histogram's "last" value; the count
// is checked so that a value can only be attributed to the command it belongs to.
class TimedRobot final : public pioneer::Robot {
 public:
  TimedRobot(pioneer::Robot& inner, std::size_t capacity) : inner_(inner), calls_(capacity) {}

  void attach(const RepeatPipeline* p) noexcept { pipeline_ = p; }

  void connect() override { inner_.connect(); }
  void disconnect() noexcept override { inner_.disconnect(); }
  void command(core::VelocityCommand cmd) noexcept override {
    if (!onControlThread()) {  // the watchdog's holds: not the commands being timed
      inner_.command(cmd);
      return;
    }
    const core::Timestamp entry = core::now();
    const std::size_t n = n_.load(std::memory_order_relaxed);
    if (n > 0 && n <= calls_.size()) fillEndToEnd(n - 1);
    inner_.command(cmd);
    const core::Timestamp returned = core::now();
    if (n < calls_.size()) calls_[n] = CommandCall{entry, returned, cmd, -1.0};
    n_.store(n + 1, std::memory_order_release);
  }
  void commandWheels(double left, double right) noexcept override { inner_.commandWheels(left, right); }
  void stop() noexcept override { inner_.stop(); }
  void emergencyStop() noexcept override { inner_.emergencyStop(); }
  void enableMotors(bool on) noexcept override { inner_.enableMotors(on); }
  [[nodiscard]] pioneer::RobotState state() const noexcept override { return inner_.state(); }
  [[nodiscard]] pioneer::RobotIdentity identity() const override { return inner_.identity(); }

  // After the pipeline stopped: the logged calls, the last one completed.
  [[nodiscard]] const std::vector<CommandCall>& finish() {
    const std::size_t n = n_.load(std::memory_order_acquire);
    if (n > 0 && n <= calls_.size()) fillEndToEnd(n - 1);
    calls_.resize(std::min(n, calls_.size()));
    return calls_;
  }

 private:
  static bool onControlThread() noexcept {
    thread_local int is_control = -1;
    if (is_control < 0) {
      char name[16] = {};
      (void)pthread_getname_np(pthread_self(), name, sizeof name);
      is_control = std::strcmp(name, "ln-control") == 0 ? 1 : 0;
    }
    return is_control == 1;
  }
  void fillEndToEnd(std::size_t i) noexcept {
    if (pipeline_ == nullptr) return;
    const core::LatencyHistogram& e2e = pipeline_->endToEnd();
    // Call i (0-based) is the (i+1)-th command sent, so its value is the (i+1)-th record.
    if (e2e.count() == i + 1) calls_[i].end_to_end_s = e2e.last();
  }

  pioneer::Robot& inner_;
  const RepeatPipeline* pipeline_ = nullptr;
  std::vector<CommandCall> calls_;
  std::atomic<std::size_t> n_{0};
};

// A Camera that forwards grab() and logs each delivered frame's capture stamp (the acquire
// thread is its only caller), for exact interval statistics.
class TimedCamera final : public camera::Camera {
 public:
  TimedCamera(camera::Camera& inner, std::size_t capacity) : inner_(inner), captures_(capacity) {}
  [[nodiscard]] camera::GrabResult grab(cv::Mat& out, core::Duration timeout) override {
    camera::GrabResult r = inner_.grab(out, timeout);
    if (r.ok()) {
      if (n_ < captures_.size()) captures_[n_] = r.capture_time;
      ++n_;
    }
    return r;
  }
  [[nodiscard]] const core::Intrinsics& intrinsics() const override { return inner_.intrinsics(); }
  [[nodiscard]] int imageType() const override { return inner_.imageType(); }
  [[nodiscard]] std::string describe() const override { return inner_.describe(); }
  [[nodiscard]] camera::CameraCounters counters() const override { return inner_.counters(); }

  // After the pipeline stopped.
  [[nodiscard]] ProfileReport::Interval intervals(double fps) const {
    ProfileReport::Interval out;
    const std::size_t n = std::min(n_, captures_.size());
    if (n < 2) return out;
    double sum = 0.0;
    double sum2 = 0.0;
    out.min_s = 1e9;
    for (std::size_t i = 1; i < n; ++i) {
      const double d = core::toSeconds(captures_[i] - captures_[i - 1]);
      sum += d;
      sum2 += d * d;
      out.min_s = std::min(out.min_s, d);
      out.max_s = std::max(out.max_s, d);
      if (fps > 0.0) out.max_jitter_s = std::max(out.max_jitter_s, std::abs(d - 1.0 / fps));
    }
    out.count = n - 1;
    out.mean_s = sum / static_cast<double>(out.count);
    out.stddev_s = std::sqrt(std::max(0.0, sum2 / static_cast<double>(out.count) - out.mean_s * out.mean_s));
    return out;
  }

 private:
  camera::Camera& inner_;
  std::vector<core::Timestamp> captures_;
  std::size_t n_ = 0;
};

// Pairs each command with the first motion write on the wire that carries its values and
// started after the command was issued, before the next one was; a command superseded
// before the driver's I/O thread came round is unpaired.
struct WirePairing {
  LatencyProfile wire;        // Robot::command() returned -> last packet written
  LatencyProfile end_to_end;  // capture -> last packet written
  std::uint64_t unpaired = 0;
  std::uint64_t late = 0;
};

WirePairing pairWithWire(const std::vector<CommandCall>& calls, const sim::WireLog& log,
                         const pioneer::ModelParams& model, bool vel2, double deadline_s) {
  WirePairing out;
  core::LatencyHistogram wire;
  core::LatencyHistogram end_to_end;
  std::size_t j = 0;
  const std::size_t n = log.size();
  for (std::size_t k = 0; k < calls.size(); ++k) {
    const CommandCall& c = calls[k];
    const core::Timestamp next = k + 1 < calls.size() ? calls[k + 1].entry : core::Timestamp::max();
    while (j < n && log[j].start < c.entry) ++j;
    std::optional<core::Timestamp> written;
    for (std::size_t i = j; i < n && log[i].start < next; ++i) {
      const sim::WireWrite& w = log[i];
      if (!w.ok) continue;
      if (vel2) {
        const double half = 0.5 * c.command.omega * model.trackWidth();
        if (w.command == pioneer::command::kVel2 &&
            w.value == pioneer::vel2Argument(c.command.v - half, c.command.v + half, model)) {
          written = w.end;
          break;
        }
      } else if (w.command == pioneer::command::kVel && w.value == pioneer::velocityArgument(c.command.v, model) &&
                 i + 1 < n && log[i + 1].command == pioneer::command::kRVel && log[i + 1].ok &&
                 log[i + 1].value == pioneer::rotVelocityArgument(c.command.omega, model)) {
        written = log[i + 1].end;
        break;
      }
    }
    if (!written || c.end_to_end_s < 0.0) {
      ++out.unpaired;
      continue;
    }
    const double to_wire = core::toSeconds(*written - c.returned);
    wire.record(to_wire);
    // capture -> sent, plus sent -> written; "sent" is stamped just after command()
    // returned, so using `returned` overstates by that instant, never understates.
    const double e2e = c.end_to_end_s + to_wire;
    end_to_end.record(e2e);
    if (e2e > deadline_s) ++out.late;
  }
  out.wire =
      latencyProfile("wire", "Robot::command() returned -> the driver's I/O thread wrote VEL+RVEL to the pty", wire);
  out.end_to_end = latencyProfile(
      "end_to_end", "capture stamp -> VEL+RVEL written on the wire (ARCOS to the simulated Pioneer's pty)", end_to_end);
  return out;
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Renders `frames` views at the path start, unpaced, on the calling thread before the
// pipeline starts: what one frame of the simulated camera costs. Wall time suffers from
// whatever else runs on the machine; the thread's CPU time does not.
struct RenderCost {
  double wall_mean_s = 0.0;
  double wall_max_s = 0.0;
  double cpu_mean_s = 0.0;
};
RenderCost renderCost(const sim::WorldDesc& world, const sim::SimCameraOptions& options, int frames) {
  sim::SimCameraOptions o = options;
  o.paced = false;
  const core::Pose2 start = sim::Path(world.path.waypoints).start();
  sim::SimCamera cam(
      world,
      [start] {
        return sim::PoseSample{start, {}, start, 0.0};
      },
      o);
  cv::Mat img(o.intrinsics.height, o.intrinsics.width, CV_8UC1);
  RenderCost c;
  const double cpu0 = threadCpuSeconds();
  for (int i = 0; i < frames; ++i) {
    const core::Timestamp t0 = core::now();
    (void)cam.grab(img, 1s);
    const double dt = core::toSeconds(core::now() - t0);
    c.wall_mean_s += dt / frames;
    c.wall_max_s = std::max(c.wall_max_s, dt);
  }
  c.cpu_mean_s = (threadCpuSeconds() - cpu0) / frames;
  return c;
}

map::Map mapFromRecording(const camera::RecordingReader& rec, const map::MapBuilderOptions& options) {
  map::MapBuilder builder(rec.meta().intrinsics, options);
  cv::Mat gray;
  const std::int64_t first = rec.rows().empty() ? 0 : rec.rows().front().capture_ns;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    rec.frame(i, gray);
    const camera::RecordingRow& row = rec.rows()[i];
    (void)builder.addFrame(gray, 1e-9 * static_cast<double>(row.capture_ns - first), row.ground_truth);
  }
  map::Map m = builder.finish();
  if (m.size() < 2) {
    throw std::runtime_error(rec.dir() + ": " + std::to_string(rec.size()) + " frames gave " +
                             std::to_string(m.size()) + " key image(s); a map needs two");
  }
  return m;
}

}  // namespace

core::DaemonConfig ProfileSpec::defaultProfileConfig() {
  core::DaemonConfig c;
  const bool two = std::thread::hardware_concurrency() >= 2;
  c.pipeline.acquire = {0, 60};
  c.pipeline.extract = {0, 50};
  c.pipeline.match = {two ? 1 : 0, 50};
  c.pipeline.control = {two ? 1 : 0, 70};
  c.pipeline.watchdog = {two ? 1 : 0, 80};
  c.pipeline.lock_memory = false;
  return c;
}

CpuStress::CpuStress(int threads) {
  for (int i = 0; i < threads; ++i) {
    threads_.emplace_back([](std::stop_token stop) {
      volatile std::uint64_t sink = 0;
      std::uint64_t x = 88172645463325252ull;
      while (!stop.stop_requested()) {
        for (int k = 0; k < 4096; ++k) {  // xorshift: pure ALU work, no memory traffic
          x ^= x << 13;
          x ^= x >> 7;
          x ^= x << 17;
        }
        sink = x;
      }
      (void)sink;
    });
  }
}

CpuStress::~CpuStress() {
  for (auto& t : threads_) t.request_stop();
}

ProfileReport runProfile(const ProfileSpec& spec) {
  if (!(spec.seconds > 0.0)) throw std::runtime_error("--seconds must be > 0");
  if (!(spec.fps > 0.0)) throw std::runtime_error("--fps must be > 0");
  auto say = [&](const std::string& m) {
    if (spec.progress) spec.progress(m);
  };
  const core::DaemonConfig& config = spec.config;
  ProfileReport report;
  report.requested_s = spec.seconds;
  report.deadline_s = config.pipeline.deadline_s;

  NavigatorOptions nav_options = NavigatorOptions::fromConfig(config);
  nav_options.control.lambda = spec.lambda.value_or(sim_loop::repeatNavigatorOptions().control.lambda);
  map::MapBuilderOptions builder = map::MapBuilderOptions::fromConfig(config);

  const bool replay = !spec.recording.empty();
  std::optional<sim::WorldDesc> world;
  std::optional<camera::RecordingReader> recording;
  core::Intrinsics K = sim::defaultIntrinsics();
  sim::SimCameraOptions camera_options;
  if (replay) {
    recording.emplace(spec.recording);
    K = recording->meta().intrinsics;
    report.source = "replay:" + spec.recording;
    report.fps = recording->meta().rate_hz;
  } else {
    world = sim::loadWorld(sim::findWorld(spec.world));
    report.source = "sim:" + spec.world;
    report.fps = spec.fps;
    camera_options.fps = spec.fps;
    camera_options.intrinsics = K;
  }

  std::unique_ptr<Navigator> navigator;
  if (!spec.map.empty()) {
    say("loading map " + spec.map);
    navigator = Navigator::load(spec.map, K, nav_options);
  } else if (replay) {
    say("building the map from " + spec.recording);
    builder.source = report.source;
    navigator = std::make_unique<Navigator>(mapFromRecording(*recording, builder), nav_options);
  } else {
    say("teaching " + spec.world + " (scripted drive, map built online)");
    sim_loop::TeachOptions teach;
    teach.fps = spec.teach_fps;
    teach.builder = builder;
    teach.builder.source = report.source;
    sim_loop::TeachResult taught = sim_loop::teach(*world, K, camera_options.mount, teach);
    if (!taught.completed || taught.collision) {
      throw std::runtime_error("the teach run of " + spec.world + " did not reach the end of the path" +
                               (taught.collision ? ": touched " + taught.collision->what : std::string()));
    }
    say("taught " + std::to_string(taught.frames) + " frames -> " + std::to_string(taught.map.size()) + " key images");
    if (!spec.save_map.empty()) map::saveMap(taught.map, spec.save_map);
    navigator = std::make_unique<Navigator>(std::move(taught.map), nav_options);
  }

  if (world) {
    const RenderCost cost = renderCost(*world, camera_options, 30);
    report.render_mean_s = cost.wall_mean_s;
    report.render_max_s = cost.wall_max_s;
    report.render_cpu_mean_s = cost.cpu_mean_s;
  }

  // Room for every command and every motion write of the run, with margin; the driver
  // resends the latest command every command_period besides.
  const double rate = report.fps > 0.0 ? report.fps : 30.0;
  const auto expected = static_cast<std::size_t>((spec.seconds + 10.0) * (rate + 10.0));
  sim::SimBenchOptions bench_options;
  // The driver as the daemon configures it (command period, link timeout, baud), not the
  // driver's own defaults: the profile measures the daemon's path to the wire.
  bench_options.arcos = devices::arcosOptions(config);
  report.command_period_s = config.robot.command_period_s;
  report.link_timeout_s = config.robot.link_timeout_s;
  bench_options.camera = camera_options;
  bench_options.wire_log_capacity = 4 * expected + 1024;
  std::unique_ptr<sim::SimBench> bench =
      world ? std::make_unique<sim::SimBench>(*world, bench_options) : std::make_unique<sim::SimBench>(bench_options);
  std::unique_ptr<camera::Camera> replay_camera;
  camera::Camera* camera = bench->camera();
  if (replay) {
    replay_camera = std::make_unique<camera::ReplayCamera>(spec.recording, camera::ReplayOptions{true, true});
    camera = replay_camera.get();
  }
  TimedRobot robot(bench->robot(), expected + 1024);
  TimedCamera timed_camera(*camera, expected + 1024);

  if (config.pipeline.lock_memory) {
    const core::MemoryLockReport mem = core::lockMemory();
    report.memory_locked = mem.locked;
  }
  // The pipeline's threads ask for SCHED_FIFO as configured; a probe thread asking for the
  // control stage's settings tells whether the OS grants it here.
  if (config.pipeline.control.priority) {
    core::ThreadReport probe;
    std::jthread t = core::startThread(
        {"ln-rt-probe", config.pipeline.control.cpu, config.pipeline.control.priority}, [](std::stop_token) {}, &probe);
    t.join();
    report.realtime_granted = probe.realtime;
    report.realtime_note = probe.warning;
  } else {
    report.realtime_note = "no SCHED_FIFO priority configured";
  }

  std::optional<CpuStress> stress;
  if (spec.stress) {
    const int n = *spec.stress > 0 ? *spec.stress : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    stress.emplace(n);
    report.stress_threads = n;
  }

  RepeatPipeline pipeline(config, timed_camera, robot, *navigator);
  robot.attach(&pipeline);
  // The live view with one viewer on its stream (--view): a real HTTP client on loopback.
  std::unique_ptr<LiveView> view;
  std::atomic<std::uint64_t> view_received{0};
  std::jthread viewer;
  if (spec.view) {
    core::ViewConfig vc = config.view;
    vc.enabled = true;
    vc.bind = "127.0.0.1";
    vc.port = 0;
    view = std::make_unique<LiveView>(vc, timed_camera.intrinsics().width, timed_camera.intrinsics().height);
    view->setMapDirectory(spec.map);  // empty for a map taught in memory: segments only
    pipeline.setLiveView(&view->slot());
    viewer = std::jthread([url = view->url() + "stream.mjpg", &view_received](std::stop_token stop) {
      try {
        MjpegReader reader(parseHttpUrl(url), 5.0);
        while (!stop.stop_requested()) {
          (void)reader.next();
          view_received.fetch_add(1, std::memory_order_relaxed);
        }
      } catch (const std::exception&) {
        // The server closed at the end of the profile (or failed: received stays low).
      }
    });
    report.view = true;
  }
  say("repeating for " + std::to_string(static_cast<int>(spec.seconds)) + " s");
  const core::Timestamp start = core::now();
  const core::Timestamp end = start + core::fromSeconds(spec.seconds);
  pipeline.start();
  core::Timestamp last = start;
  core::Timestamp next_say = start + 10s;
  std::string reasons;
  while (true) {
    core::sleepUntil(std::min(end, last + 100ms));
    const core::Timestamp t = core::now();
    const StatusSnapshot s = pipeline.status();
    if (s.nav_state == NavState::navigating) report.navigating_s += core::toSeconds(t - last);
    report.end_state = s.nav_state ? toString(*s.nav_state) : "";
    if (pipeline.latched()) {
      ++report.latches;
      const std::string why = toString(pipeline.faultReason());
      if (reasons.find(why) == std::string::npos) reasons += (reasons.empty() ? "" : ",") + why;
      if (!spec.release_latches) break;
      say("emergency stop latched (" + why + "): released, the profile goes on");
      pipeline.release();
    }
    last = t;
    if (spec.on_repeat) spec.on_repeat(core::toSeconds(t - start), s);
    if (t >= end) break;
    if (!spec.on_repeat && t >= next_say) {
      say(std::to_string(static_cast<int>(core::toSeconds(t - start))) + " s: " + report.end_state + ", frames " +
          std::to_string(s.frames) + ", misses " + std::to_string(s.deadline_misses));
      next_say += 10s;
    }
  }
  pipeline.stop();
  report.measured_s = core::toSeconds(core::now() - start);
  if (view) {
    const LiveViewStats vs = view->stats();
    report.view_frames_received = view_received.load();
    report.view_fps = static_cast<double>(report.view_frames_received) / report.measured_s;
    report.view_frames_published = vs.frames_published;
    report.view_frames_dropped = vs.server.frames_dropped;
    report.view_draw_ms_max = vs.draw_ms_max;
    report.view_draw_ms_last = vs.draw_ms_last;
    viewer.request_stop();
    view.reset();  // closes the viewer's connection: its thread ends
    viewer = {};
  }
  stress.reset();
  report.latch_reasons = reasons;

  report.frames = pipeline.frames();
  report.commands_sent = pipeline.commandsSent();
  report.deadline_misses = pipeline.deadlineMisses();
  report.longest_miss_run = pipeline.longestMissRun();
  report.drops = pipeline.drops();
  report.skipped = pipeline.skipped();
  report.stages.push_back(latencyProfile(
      "acquire",
      world ? "capture stamp -> frame rendered and in hand (the "
              "simulated camera renders after stamping)"
            : "capture stamp (the recording's schedule, replay start + recorded offset) -> frame decoded and in hand",
      pipeline.stageLatency(Stage::acquire)));
  report.stages.push_back(latencyProfile("extract", "frame taken from the ring -> lines and LBD extracted",
                                         pipeline.stageLatency(Stage::extract)));
  report.stages.push_back(latencyProfile("match", "features extracted -> Navigator::feed done (match, switch, IBVS)",
                                         pipeline.stageLatency(Stage::match)));
  report.stages.push_back(latencyProfile("control", "command matched -> Robot::command() returned (safety gate)",
                                         pipeline.stageLatency(Stage::control)));
  report.end_to_end_pipeline = latencyProfile(
      "end_to_end_pipeline", "capture stamp -> Robot::command() returned (RepeatPipeline's own end point)",
      pipeline.endToEnd());
  report.period =
      latencyProfile("period", "between consecutive frames at acquisition (nominal 1/fps)", pipeline.periodJitter());

  report.capture_interval = timed_camera.intervals(report.fps);

  const std::vector<CommandCall>& calls = robot.finish();
  if (const sim::WireLog* log = bench->wire(); log != nullptr && log->overflowed() == 0) {
    const WirePairing w =
        pairWithWire(calls, *log, bench->model(), bench_options.arcos.use_vel2, config.pipeline.deadline_s);
    report.wire_measured = w.end_to_end.p.count > 0;
    report.wire_unpaired = w.unpaired;
    report.wire_deadline_misses = w.late;
    if (report.wire_measured) {
      report.stages.push_back(w.wire);
      report.end_to_end = w.end_to_end;
    }
  }
  if (!report.wire_measured) {
    report.end_to_end = report.end_to_end_pipeline;
    report.end_to_end.name = "end_to_end";
  }
  report.load_average = loadAverage();
  return report;
}

}  // namespace linenav::pipeline
