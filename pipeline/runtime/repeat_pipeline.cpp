// SPDX-License-Identifier: MIT
// The threaded repeat pipeline; see repeat_pipeline.hpp.
#include "linenav/pipeline/runtime/repeat_pipeline.hpp"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cstring>

namespace linenav::pipeline {

namespace {

using namespace std::chrono_literals;

core::ThreadOptions threadOptions(const char* name, const core::StageThreadConfig& c) {
  return core::ThreadOptions{name, c.cpu, c.priority};
}

// Idle stages poll their input ring this often; small against the 167 ms deadline.
constexpr auto kPoll = 500us;

}  // namespace

RepeatPipeline::RepeatPipeline(const core::DaemonConfig& config, camera::Camera& camera, pioneer::Robot& robot,
                               Navigator& navigator, EstopLatch* latch)
    : config_(config),
      camera_(camera),
      robot_(robot),
      navigator_(navigator),
      own_latch_(latch == nullptr ? std::make_unique<EstopLatch>(std::string()) : nullptr),
      latch_(latch == nullptr ? own_latch_.get() : latch),
      pool_(static_cast<std::size_t>(config.pipeline.frame_pool_slots),
            core::ImageFormat{camera.intrinsics().width, camera.intrinsics().height, 1}),
      frames_ring_(static_cast<std::size_t>(config.pipeline.ring_capacity)),
      commands_ring_(static_cast<std::size_t>(config.pipeline.ring_capacity)),
      governor_(makeObstacleGovernor(config.obstacle, robotModel(robot.identity()))),
      sonar_count_(governor_ ? obstacleGeometry(robotModel(robot.identity())).sonar.size() : 0) {
  obstacle_.store(ObstaclePublished{governor_.has_value(), {}, {}});
}

RepeatPipeline::~RepeatPipeline() { stop(); }

void RepeatPipeline::setLiveView(ViewSlot* view) {
  const core::ImageFormat& f = pool_.format();
  if (view != nullptr && (view->width() != f.width || view->height() != f.height)) {
    throw std::invalid_argument("RepeatPipeline::setLiveView: the view is " + std::to_string(view->width()) + "x" +
                                std::to_string(view->height()) + ", the camera " + std::to_string(f.width) + "x" +
                                std::to_string(f.height));
  }
  view_ = view;
  for (cv::Mat& m : view_images_) m = view == nullptr ? cv::Mat() : cv::Mat(f.height, f.width, CV_8UC1, cv::Scalar(0));
}

void RepeatPipeline::beat(Stage s) noexcept {
  heartbeat_ns_[static_cast<std::size_t>(s)].store(core::toNs(core::now()), std::memory_order_release);
}

void RepeatPipeline::start() {
  started_ = core::now();
  for (std::size_t i = 0; i < kStageCount; ++i) beat(static_cast<Stage>(i));
  last_frame_ns_.store(core::toNs(started_), std::memory_order_release);
  last_command_capture_ns_.store(core::toNs(started_), std::memory_order_release);
  const auto& p = config_.pipeline;
  control_ = core::startThread(threadOptions("ln-control", p.control), [this](std::stop_token s) { controlLoop(s); });
  match_ = core::startThread(threadOptions("ln-match", p.match), [this](std::stop_token s) { matchLoop(s); });
  extract_ = core::startThread(threadOptions("ln-extract", p.extract), [this](std::stop_token s) { extractLoop(s); });
  acquire_ = core::startThread(threadOptions("ln-acquire", p.acquire), [this](std::stop_token s) { acquireLoop(s); });
  watchdog_ =
      core::startThread(threadOptions("ln-watchdog", p.watchdog), [this](std::stop_token s) { watchdogLoop(s); });
}

void RepeatPipeline::stop() {
  for (std::jthread* t : {&watchdog_, &acquire_, &extract_, &match_, &control_}) {
    t->request_stop();
  }
  for (std::jthread* t : {&watchdog_, &acquire_, &extract_, &match_, &control_}) {
    if (t->joinable()) t->join();
  }
  robot_.stop();
}

void RepeatPipeline::release() {
  if (!own_latch_) throw std::logic_error("RepeatPipeline::release: the latch belongs to the daemon");
  localization_lost_.store(false, std::memory_order_release);
  consecutive_misses_.store(0, std::memory_order_release);
  navigator_restart_pending_.store(true, std::memory_order_release);
  // The trip's requester (the watchdog) finishes writing its detail within microseconds.
  for (;;) {
    (void)own_latch_->record();
    if (own_latch_->release()) break;
    core::sleepUntil(core::now() + std::chrono::microseconds(100));
  }
  robot_.enableMotors(true);
}

void RepeatPipeline::acquireLoop(std::stop_token stop) {
  std::optional<core::FrameRef> held;  // a slot we own and may grab into again
  core::Timestamp previous{};
  while (!stop.stop_requested()) {
    beat(Stage::acquire);
    if (!held) held = pool_.acquire();
    if (!held) {  // every slot is downstream: the consumers are behind
      core::sleepUntil(core::now() + kPoll);
      continue;
    }
    const core::FrameRef ref = *held;
    cv::Mat image(ref->format.height, ref->format.width, CV_8UC1, ref->pixels);
    const camera::GrabResult got = camera_.grab(image, 100ms);
    if (!got.ok()) continue;  // timeouts and loss are judged by the watchdog
    const core::Timestamp t = core::now();
    ref->capture_time = got.capture_time;
    ref->sequence = got.sequence;
    last_frame_ns_.store(core::toNs(t), std::memory_order_release);
    frames_.fetch_add(1, std::memory_order_relaxed);
    if (previous != core::Timestamp{}) period_jitter_.record(core::toSeconds(t - previous));
    previous = t;
    stage_latency_[static_cast<std::size_t>(Stage::acquire)].record(core::toSeconds(t - got.capture_time));
    if (trace_) {
      trace_->acquired.append(AcquireRecord{got.capture_time, t, got.sequence, got.ground_truth.has_value(),
                                            got.ground_truth.value_or(core::Pose2{})});
    }
    if (frames_ring_.tryPush(ref)) held.reset();  // else keep the slot and grab into it again
  }
  // A slot still held here is not released: only the extract thread may return slots (the
  // pool's free ring has one producer), and the pool goes away with the pipeline.
}

void RepeatPipeline::extractLoop(std::stop_token stop) {
  features::Extractor extractor(camera_.intrinsics(), navigator_.options().extractor);
  while (!stop.stop_requested()) {
    beat(Stage::extract);
    auto latest = frames_ring_.popLatest([this](core::FrameRef&& skipped) noexcept { (void)pool_.release(skipped); });
    if (!latest.item) {
      core::sleepUntil(core::now() + kPoll);
      continue;
    }
    const core::FrameRef ref = *latest.item;
    const std::optional<std::uint32_t> slot = features_.claim();
    if (!slot) {  // the match stage holds every slot: drop this frame (counted)
      (void)pool_.release(ref);
      continue;
    }
    const core::Timestamp acquired = core::now();
    const cv::Mat image(ref->format.height, ref->format.width, CV_8UC1, ref->pixels);
    extractor.extract(image, features_.payload(*slot));
    // The live view's copy of the frame, travelling with its features slot (only while wanted).
    const bool view_image = view_ != nullptr && view_->wanted();
    if (view_image) image.copyTo(view_images_[*slot]);
    const core::Timestamp capture = ref->capture_time;
    (void)pool_.release(ref);
    const core::Timestamp done = core::now();
    stage_latency_[static_cast<std::size_t>(Stage::extract)].record(core::toSeconds(done - acquired));
    features_.publish(*slot,
                      FeaturesMeta{static_cast<std::uint32_t>(latest.skipped), capture, acquired, done, view_image});
  }
}

void RepeatPipeline::matchLoop(std::stop_token stop) {
  while (!stop.stop_requested()) {
    beat(Stage::match);
    if (navigator_restart_pending_.exchange(false)) navigator_.restart();
    const auto latest = features_.takeLatest();  // stale feature sets go back to extract
    if (!latest) {
      core::sleepUntil(core::now() + kPoll);
      continue;
    }
    const FeaturesMeta& item = latest->meta;
    if (const std::int64_t stall = stall_ns_.exchange(0); stall > 0) {
      core::sleepUntil(core::now() + core::Duration(stall));  // injected fault
    }
    // A frame that went through initial localization (every key image) may take longer
    // than a deadline; only frames tracked while already navigating count as driving.
    const bool was_navigating = navigator_.state() == NavState::navigating;
    // What the governor and the watchdog let through, for the end approach's distance bound.
    navigator_.noteSentSpeed(sent_v_.load(std::memory_order_acquire));
    const NavStep& step = navigator_.feed(features_.payload(latest->slot), item.capture);
    // The live view reads the slot's frame and features before the slot goes back to extract.
    if (view_ != nullptr && view_->wanted()) {  // a buffer swap and a few copies, no wait
      fillViewFrame(view_->buffer().back(), view_images_[latest->slot], item.view_image,
                    features_.payload(latest->slot), navigator_, step, item.capture,
                    core::toSeconds(core::now() - item.capture) * 1e3);
      view_->buffer().publish();
    }
    features_.giveBack(latest->slot);
    const core::Timestamp done = core::now();
    stage_latency_[static_cast<std::size_t>(Stage::match)].record(core::toSeconds(done - item.extracted));
    const NavDiagnostics& d = step.diag;
    // A loss lasts from its first lost frame until a frame is tracked again with a usable
    // control law. Re-placed by initial localization but unable to steer (a degenerate J_a
    // that declares the loss again after lost_after_frames) is still lost: a robot standing
    // in front of the same useless view, re-localizing onto it in a loop, latches like one
    // that never re-localizes.
    bool in_loss = localization_lost_.load(std::memory_order_relaxed);
    if (d.state == NavState::lost) {
      if (!in_loss) {
        // Before the flag (release below): the watchdog reads the flag, then this.
        lost_since_ns_.store(core::toNs(item.capture), std::memory_order_relaxed);
        losses_.fetch_add(1, std::memory_order_relaxed);
      }
      in_loss = true;
    } else if (in_loss) {
      const bool steering = d.state == NavState::navigating &&
                            (d.ibvs == control::IbvsStatus::ok || d.ibvs == control::IbvsStatus::guarded);
      if (steering || d.state == NavState::end_of_map) in_loss = false;
    }
    localization_lost_.store(in_loss, std::memory_order_release);
    nav_state_.store(d.state, std::memory_order_release);
    nav_.store(NavPublished{d.I_P, d.I_N, d.I_NN, d.counts.n_a_N, d.counts.n_a_N_NN, d.state, d.bridging,
                            d.bridges, step.command.v, step.command.omega});
    if (trace_) {
      trace_->navigated.append(NavRecord{item.capture, item.acquired, item.extracted, done,
                                         item.skipped + static_cast<std::uint32_t>(latest->skipped), d, step.command});
    }
    (void)commands_ring_.tryPush(
        CommandItem{step.command, item.capture, done, d.state == NavState::end_of_map,
                    was_navigating && d.state == NavState::navigating});
  }
}

void RepeatPipeline::controlLoop(std::stop_token stop) {
  int run = 0;
  while (!stop.stop_requested()) {
    beat(Stage::control);
    auto latest = commands_ring_.popLatest();
    if (!latest.item) {
      core::sleepUntil(core::now() + kPoll);
      continue;
    }
    const CommandItem& c = *latest.item;
    // The obstacle governor: only ever lowers the navigator's command (never reverses); the
    // latch, the deadline gate and the watchdog still decide after it.
    core::VelocityCommand command = c.command;
    control::ObstacleStatus obstacle;
    if (governor_) {
      const pioneer::RobotState robot = robot_.state();
      const control::GovernorOutput g = governor_->update(c.command, obstacleInput(robot, sonar_count_, core::now()));
      command = g.command;
      obstacle = g.status;
      obstacle_.store(ObstaclePublished{true, g.status, governor_->counters(), core::now()});
    }
    const bool governed = governor_.has_value();
    if (latch_->tripped()) {  // the watchdog (or whoever tripped it) has stopped the robot
      if (trace_) {
        trace_->sent.append(
            SendRecord{c.capture, core::now(), SendRecord::Verdict::latched, command, governed, obstacle});
      }
      continue;
    }
    const core::Deadline deadline{c.capture, core::fromSeconds(config_.pipeline.deadline_s)};
    const control::GateOutput out = gate_.admit(command, deadline, core::now());
    if (out.verdict == control::GateVerdict::refused_late) {
      misses_.fetch_add(1, std::memory_order_relaxed);
      if (trace_) {
        trace_->sent.append(SendRecord{c.capture, core::now(), SendRecord::Verdict::late, command, governed, obstacle});
      }
      // A late command from a frame that was not tracked while driving (initial
      // localization over every key image can take longer than a deadline) is counted but
      // does not build towards the latch: the robot stood still while it was computed.
      if (!c.moving) continue;
      ++run;
      consecutive_misses_.store(run, std::memory_order_release);
      longest_miss_run_.store(std::max(run, longest_miss_run_.load(std::memory_order_relaxed)),
                              std::memory_order_relaxed);
      continue;
    }
    if (!out.passed()) continue;  // not finite: refused and counted by the gate
    // The latch may trip between the check above and this call: whoever trips it has called
    // Robot::emergencyStop() first, and the driver refuses every command after that.
    run = 0;
    consecutive_misses_.store(0, std::memory_order_release);
    // Robot::command entry point (repeat). Safe: this stage runs only between start() and
    // stop(), which only the daemon's startRepeat()/resume() (an operator's `repeat` or
    // `resume`) and its stops call; the command passed the latch check above and the
    // deadline gate; a trip after the check is caught by the driver's own latch.
    robot_.command(out.command);
    sent_v_.store(out.command.v, std::memory_order_release);
    const core::Timestamp sent = core::now();
    sent_.fetch_add(1, std::memory_order_relaxed);
    last_command_capture_ns_.store(core::toNs(c.capture), std::memory_order_release);
    stage_latency_[static_cast<std::size_t>(Stage::control)].record(core::toSeconds(sent - c.matched));
    end_to_end_.record(core::toSeconds(sent - c.capture));
    if (trace_) {
      trace_->sent.append(SendRecord{c.capture, sent, SendRecord::Verdict::sent, out.command, governed, obstacle});
    }
  }
}

void RepeatPipeline::watchdogLoop(std::stop_token stop) {
  WatchdogParams params;
  params.deadline = core::fromSeconds(config_.pipeline.deadline_s);
  params.stall = core::fromSeconds(config_.pipeline.stall_s);
  params.camera_lost_after = core::fromSeconds(config_.camera.lost_after_s);
  params.max_consecutive_misses = config_.pipeline.max_consecutive_misses;
  params.hold_lead = core::fromSeconds(2.0 / config_.pipeline.watchdog_hz + 0.010);
  params.lost_latch_after = core::fromSeconds(config_.pipeline.lost_latch_s);
  core::PeriodicTimer timer(core::fromSeconds(1.0 / config_.pipeline.watchdog_hz));
  bool holding = false;
  core::Timestamp held_for_obstacle{};  // the last tick the governor held the robot for an obstacle
  while (!stop.stop_requested()) {
    const core::Timestamp now = timer.wait();
    WatchdogInputs in;
    for (std::size_t i = 0; i < kStageCount; ++i) {
      in.heartbeat[i] = core::fromNs(heartbeat_ns_[i].load(std::memory_order_acquire));
      in.stage_running[i] = true;
    }
    in.last_frame = core::fromNs(last_frame_ns_.load(std::memory_order_acquire));
    in.last_command_capture = core::fromNs(last_command_capture_ns_.load(std::memory_order_acquire));
    in.moving_mode = nav_state_.load(std::memory_order_acquire) == NavState::navigating;
    in.camera_expected = true;
    in.consecutive_misses = consecutive_misses_.load(std::memory_order_acquire);
    const pioneer::RobotState robot = robot_.state();
    in.robot_link_ok = robot.link == pioneer::LinkState::kConnected;
    in.localization_lost = localization_lost_.load(std::memory_order_acquire);
    in.lost_since = core::fromNs(lost_since_ns_.load(std::memory_order_relaxed));
    // The loss-while-obstructed rule (obstacle_stage.hpp): a loss with something in the
    // robot's way counts only from the moment the way was clear.
    if (heldForObstacle(obstacle_.load(), now, params.deadline)) held_for_obstacle = now;
    in.lost_since = lossClockStart(in.lost_since, held_for_obstacle);
    if (in.localization_lost) in.moving_mode = true;  // lost is judged as a moving fault

    const WatchdogVerdict v = judge(params, in, now);
    healthy_.store(v.healthy, std::memory_order_release);
    if (v.latch != FaultReason::none && !latch_->tripped()) {
      // The robot first: the latch records the stop, the daemon's supervisor persists and
      // logs it off this thread.
      robot_.emergencyStop();
      (void)latch_->trip(v.latch, v.detail);
    }
    // Robot::command entry point (the hold). Safe: zero velocity only.
    if (v.hold && !holding && !latch_->tripped()) {
      robot_.command({0.0, 0.0});
      sent_v_.store(0.0, std::memory_order_release);
    }
    if (v.latch != FaultReason::none) sent_v_.store(0.0, std::memory_order_release);
    holding = v.hold;
    hold_.store(v.hold, std::memory_order_release);
    if (v.healthy) sd_notify(0, "WATCHDOG=1");
  }
}

std::uint64_t RepeatPipeline::drops() const noexcept {
  return frames_ring_.dropped() + features_.starved() + commands_ring_.dropped() + pool_.exhausted();
}

std::uint64_t RepeatPipeline::skipped() const noexcept {
  return frames_ring_.skipped() + features_.skipped() + commands_ring_.skipped();
}

StatusSnapshot RepeatPipeline::status() const {
  StatusSnapshot s;
  s.mode = RunMode::repeat;
  const NavPublished nav = nav_.load();
  s.nav_state = nav.state;
  s.bridging = nav.bridging;
  s.bridges = nav.bridges;
  s.key_images = static_cast<int>(navigator_.map().size());
  s.key_P = nav.I_P;
  s.key_N = nav.I_N;
  s.key_NN = nav.I_NN;
  s.route = navigator_.routeName();
  s.node_P = navigator_.node(nav.I_P);
  s.node_N = navigator_.node(nav.I_N);
  s.node_NN = navigator_.node(nav.I_NN);
  s.matches_a_N = nav.n_a_N;
  s.matches_a_N_NN = nav.n_a_N_NN;
  s.v = nav.v;
  s.omega = nav.omega;
  auto summary = [](const core::LatencyHistogram& h) {
    return LatencySummary{h.last(), h.quantile(0.5), h.quantile(0.99), h.max(), h.count()};
  };
  for (std::size_t i = 0; i < kStageCount; ++i) s.stages[i] = summary(stage_latency_[i]);
  s.end_to_end = summary(end_to_end_);
  s.frames = frames();
  s.commands_sent = commandsSent();
  s.deadline_misses = deadlineMisses();
  s.consecutive_misses = consecutive_misses_.load(std::memory_order_relaxed);
  s.drops = drops();
  s.skipped = skipped();
  s.localization_losses = losses_.load(std::memory_order_relaxed);
  s.hold = hold_.load(std::memory_order_relaxed);
  const LatchRecord latch = latch_->current();
  s.estop = latch.reason != FaultReason::none;
  s.estop_reason = latch.reason;
  s.estop_detail = latch.detailText();
  s.healthy = healthy();
  s.robot = robotStatus(robot_.state());
  const ObstaclePublished obstacle = obstacle_.load();
  s.obstacle = obstacleView(obstacle);
  s.lost_while_obstructed = localization_lost_.load(std::memory_order_relaxed) &&
                            heldForObstacle(obstacle, core::now(), core::fromSeconds(config_.pipeline.deadline_s));
  s.uptime_s = core::toSeconds(core::now() - started_);
  return s;
}

}  // namespace linenav::pipeline
