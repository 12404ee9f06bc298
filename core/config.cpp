// SPDX-License-Identifier: MIT
// Reading and validating DaemonConfig; see config.hpp. Keep conf/linenavd.yaml in step.
#include "linenav/core/config.hpp"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "linenav/core/profile.hpp"

namespace linenav::core {

namespace {

// A stage pinned to a CPU this machine does not have would run unpinned (core/thread.hpp):
// the config is for the machine the daemon runs on, so that is refused here.
int machineCpus() {
  const long n = ::sysconf(_SC_NPROCESSORS_CONF);
  return n > 0 ? static_cast<int>(std::min<long>(n, CPU_SETSIZE)) : 1;
}

void readThread(YamlReader& parent, const std::string& key, StageThreadConfig& out) {
  YamlReader r = parent.section(key);
  const int cpus = machineCpus();
  r.getOptional<int>("cpu", out.cpu, Check<int>([cpus](const int& cpu) {
                       return (cpu >= 0 && cpu < cpus) ? std::string()
                                                       : "must be in [0, " + std::to_string(cpus - 1) +
                                                             "] (this machine has " + std::to_string(cpus) + " CPUs)";
                     }));
  r.getOptional<int>("priority", out.priority, inRange(1, 99));
  r.finish();
}

}  // namespace

DaemonConfig readConfig(YamlReader& root) {
  return readConfig(root, readProfile(root));
}

DaemonConfig readConfig(YamlReader& root, DaemonConfig c) {
  {
    YamlReader r = root.section("camera");
    r.get("uri", c.camera.uri, nonEmpty());
    r.get("width", c.camera.width, inRange(16, 8192));
    r.get("height", c.camera.height, inRange(16, 8192));
    r.get("fps", c.camera.fps, aboveAndAtMost(0.0, 1000.0));
    r.get("calibration", c.camera.calibration);
    r.get("undistort", c.camera.undistort);
    r.get("lost_after_s", c.camera.lost_after_s, aboveAndAtMost(0.0, 10.0));
    r.finish();
  }
  {
    YamlReader r = root.section("robot");
    r.get("port", c.robot.port, nonEmpty());
    r.get("baud", c.robot.baud, Check<int>([](const int& b) {
            switch (b) {
              case 9600: case 19200: case 38400: case 57600: case 115200: return std::string();
              default: return std::string("must be one of 9600, 19200, 38400, 57600, 115200");
            }
          }));
    r.get("command_period_s", c.robot.command_period_s, inRange(0.01, 0.5));
    r.get("link_timeout_s", c.robot.link_timeout_s, aboveAndAtMost(0.0, 2.0));
    r.get("reconnect", c.robot.reconnect, oneOf({"never", "always"}));
    // The driver sends at least every command_period_s and each command is answered by a
    // SIP; a shorter timeout would call every healthy link lost (pioneer::ArcosOptions).
    if (c.robot.link_timeout_s <= c.robot.command_period_s) {
      r.fail("link_timeout_s", numberText(c.robot.link_timeout_s) + " s must be longer than robot.command_period_s (" +
                                   numberText(c.robot.command_period_s) + " s)");
    }
    readThread(r, "io_thread", c.robot.io_thread);
    r.finish();
  }
  {
    YamlReader r = root.section("gamepad");
    r.get("device", c.gamepad.device);
    r.get("max_v", c.gamepad.max_v, inRange(0.0, 1.2));
    r.get("max_omega", c.gamepad.max_omega, inRange(0.0, 5.23));
    r.finish();
  }
  {
    YamlReader r = root.section("navigation");
    r.get("map", c.navigation.map);
    r.get("min_three_view_matches", c.navigation.min_three_view_matches, inRange(13, 10000));
    r.get("min_inlier_ratio", c.navigation.min_inlier_ratio, inRange(0.0, 1.0));
    r.get("min_three_view_fraction", c.navigation.min_three_view_fraction, inRange(0.0, 1.0));
    r.get("min_motion_px", c.navigation.min_motion_px, inRange(0.0, 100.0));
    r.get("rematch_key_lines", c.navigation.rematch_key_lines);
    r.get("trifocal_threshold_px", c.navigation.trifocal_threshold_px, inRange(0.1, 20.0));
    r.get("lost_after_frames", c.navigation.lost_after_frames, inRange(1, 1000));
    r.get("min_matches", c.navigation.min_matches, inRange(1, 10000));
    r.get("bridge_rad", c.navigation.bridge_rad, inRange(0.0, 3.2));
    r.get("bridge_s", c.navigation.bridge_s, inRange(0.0, 60.0));
    r.get("bridge_keys", c.navigation.bridge_keys, inRange(1, 1000));
    r.get("segment_check", c.navigation.segment_check);
    r.get("initial_agreement", c.navigation.initial_agreement, inRange(1, 100));
    r.get("degenerate_hold_s", c.navigation.degenerate_hold_s, inRange(0.0, 10.0));
    r.get("degenerate_decay_s", c.navigation.degenerate_decay_s, inRange(0.0, 10.0));
    r.get("end_approach", c.navigation.end_approach);
    r.get("end_slow_m", c.navigation.end_slow_m, inRange(0.0, 10.0));
    r.get("end_speed", c.navigation.end_speed, inRange(0.005, 1.2));
    r.get("ambiguity_ratio", c.navigation.ambiguity_ratio, inRange(0.0, 1.0));
    r.get("switch_trial_frames", c.navigation.switch_trial_frames, inRange(0, 100));
    r.finish();
  }
  {
    YamlReader r = root.section("features");
    r.get("describe_smoothing_px", c.features.describe_smoothing_px, inRange(0.0, 10.0));
    r.finish();
  }
  {
    YamlReader r = root.section("matching");
    r.get("three_view_nearest", c.matching.three_view_nearest);
    r.finish();
  }
  {
    YamlReader r = root.section("control");
    r.get("lambda", c.control.lambda, aboveAndAtMost(0.0, 100.0));
    r.get("h1", c.control.h1, inRange(0.0, 1.0));
    r.get("h2", c.control.h2, inRange(0.0, 1.0));
    r.get("epsilon", c.control.epsilon, aboveAndAtMost(0.0, 1.0));
    r.get("lateral_gain", c.control.lateral_gain, inRange(0.0, 20.0));
    r.get("outlier_k", c.control.outlier_k, inRange(0.0, 100.0));
    r.get("min_three_view_lines", c.control.min_three_view_lines, inRange(3, 1000));
    r.get("two_view_h2", c.control.two_view_h2, inRange(0.0, 1.0));
    r.get("j_a_min", c.control.j_a_min, inRange(0.0, 10.0));
    r.get("v_straight", c.control.v_straight, inRange(0.0, 1.2));
    r.get("v_turn", c.control.v_turn, inRange(0.0, 1.2));
    r.get("turn_omega", c.control.turn_omega, aboveAndAtMost(0.0, 5.24));
    r.get("turn_exit_fraction", c.control.turn_exit_fraction, inRange(0.0, 1.0));
    r.get("turn_hold_s", c.control.turn_hold_s, inRange(0.0, 60.0));
    r.get("max_v", c.control.max_v, inRange(0.0, 1.2));
    r.get("max_omega", c.control.max_omega, inRange(0.0, 5.24));
    r.get("accel", c.control.accel, aboveAndAtMost(0.0, 10.0));
    r.get("camera_offset", c.control.camera_offset, inRange(-1.0, 1.0));
    if (std::abs(c.control.h1 + c.control.h2 - 1.0) > 1e-9) {
      r.fail("h2", "h1 + h2 must be 1 (eq. 14), got " + std::to_string(c.control.h1 + c.control.h2));
    }
    if (c.control.v_turn > c.control.v_straight) {
      r.fail("v_turn", "must not exceed control.v_straight");
    }
    r.finish();
  }
  {
    YamlReader r = root.section("obstacle");
    ObstacleConfig& o = c.obstacle;
    r.get("enabled", o.enabled);
    r.get("slow_distance", o.slow_distance, aboveAndAtMost(0.0, 5.0));
    r.get("stop_distance", o.stop_distance, aboveAndAtMost(0.0, 5.0));
    r.get("corridor_margin", o.corridor_margin, inRange(0.0, 1.0));
    r.get("creep_speed", o.creep_speed, aboveAndAtMost(0.0, 1.2));
    r.get("deceleration", o.deceleration, aboveAndAtMost(0.0, 10.0));
    r.get("reaction_time", o.reaction_time, inRange(0.0, 2.0));
    r.get("resume_distance", o.resume_distance, inRange(0.0, 5.0));
    r.get("resume_delay_s", o.resume_delay_s, inRange(0.0, 600.0));
    r.get("resume_accel", o.resume_accel, aboveAndAtMost(0.0, 10.0));
    r.get("rotate_margin", o.rotate_margin, inRange(0.0, 2.0));
    r.get("silent_timeout_s", o.silent_timeout_s, aboveAndAtMost(0.0, 10.0));
    r.get("cone_spread", o.cone_spread, inRange(0.0, 1.0));
    if (o.slow_distance <= o.stop_distance) {
      r.fail("slow_distance", numberText(o.slow_distance) + " m must be more than obstacle.stop_distance (" +
                                  numberText(o.stop_distance) + " m)");
    }
    r.finish();
  }
  {
    YamlReader r = root.section("pipeline");
    r.get("deadline_s", c.pipeline.deadline_s, inRange(0.01, 2.0));
    r.get("stall_s", c.pipeline.stall_s, aboveAndAtMost(0.0, 5.0));
    r.get("max_consecutive_misses", c.pipeline.max_consecutive_misses, inRange(1, 1000));
    r.get("lost_latch_s", c.pipeline.lost_latch_s, inRange(0.0, 10.0));
    r.get("ring_capacity", c.pipeline.ring_capacity, Check<int>([](const int& n) {
            return (n >= 2 && n <= 1024 && (n & (n - 1)) == 0) ? std::string()
                                                                 : std::string("must be a power of two in [2, 1024]");
          }));
    r.get("frame_pool_slots", c.pipeline.frame_pool_slots, inRange(2, 256));
    r.get("lock_memory", c.pipeline.lock_memory);
    r.get("watchdog_hz", c.pipeline.watchdog_hz, inRange(10.0, 1000.0));
    YamlReader threads = r.section("threads");
    readThread(threads, "acquire", c.pipeline.acquire);
    readThread(threads, "extract", c.pipeline.extract);
    readThread(threads, "match", c.pipeline.match);
    readThread(threads, "control", c.pipeline.control);
    readThread(threads, "watchdog", c.pipeline.watchdog);
    threads.finish();
    // The robot port's I/O thread must not be preempted by a stage it serves. Left out, it
    // takes one above the highest stage priority: stages in SCHED_FIFO never run above it.
    int highest_stage = 0;
    for (const StageThreadConfig* t :
         {&c.pipeline.acquire, &c.pipeline.extract, &c.pipeline.match, &c.pipeline.control, &c.pipeline.watchdog}) {
      if (t->priority) highest_stage = std::max(highest_stage, *t->priority);
    }
    if (c.robot.io_thread.priority && *c.robot.io_thread.priority <= highest_stage) {
      root.section("robot")
          .section("io_thread")
          .fail("priority", "must be above every pipeline.threads priority (" + std::to_string(highest_stage) + ")");
    }
    if (!c.robot.io_thread.priority && highest_stage > 0) {
      if (highest_stage >= 99) {
        root.section("robot")
            .section("io_thread")
            .fail("priority", "cannot be above a pipeline.threads priority of 99: lower the stages' priorities");
      }
      c.robot.io_thread.priority = highest_stage + 1;
    }
    r.finish();
  }
  {
    YamlReader r = root.section("status");
    r.get("socket", c.status.socket, nonEmpty());
    r.get("socket_mode", c.status.socket_mode, Check<std::string>([](const std::string& m) {
            const bool octal = !m.empty() && m.size() <= 4 && m.find_first_not_of("01234567") == std::string::npos;
            return octal ? std::string() : std::string("must be octal permission digits such as \"0660\"");
          }));
    r.get("max_clients", c.status.max_clients, inRange(1, 1024));
    r.get("idle_timeout_s", c.status.idle_timeout_s, inRange(0.1, 3600.0));
    r.finish();
  }
  {
    YamlReader r = root.section("view");
    r.get("enabled", c.view.enabled);
    r.get("bind", c.view.bind, Check<std::string>([](const std::string& a) {
            int parts[4];
            char tail = 0;
            const bool dotted =
                std::sscanf(a.c_str(), "%d.%d.%d.%d%c", &parts[0], &parts[1], &parts[2], &parts[3], &tail) == 4 &&
                std::all_of(parts, parts + 4, [](int p) { return p >= 0 && p <= 255; }) &&
                a.find_first_not_of("0123456789.") == std::string::npos;
            return dotted ? std::string() : std::string("must be an IPv4 address such as 127.0.0.1");
          }));
    r.get("port", c.view.port, inRange(0, 65535));
    r.get("max_fps", c.view.max_fps, aboveAndAtMost(0.0, 60.0));
    r.get("max_clients", c.view.max_clients, inRange(1, 64));
    r.get("jpeg_quality", c.view.jpeg_quality, inRange(1, 100));
    r.get("client_timeout_s", c.view.client_timeout_s, inRange(0.1, 600.0));
    r.finish();
  }
  {
    YamlReader r = root.section("access");
    r.get("operator_user", c.access.operator_user);
    r.get("operator_group", c.access.operator_group);
    r.get("owner_is_operator", c.access.owner_is_operator);
    r.get("path_roots", c.access.path_roots);
    r.finish();
  }
  {
    YamlReader r = root.section("state");
    r.get("dir", c.state.dir);
    r.get("runs_kept", c.state.runs_kept, inRange(0, 10000));
    r.get("run_max_frames", c.state.run_max_frames, inRange(100, 10000000));
    r.finish();
  }
  {
    YamlReader r = root.section("teach");
    r.get("driver", c.teach.driver, oneOf({"gamepad", "path"}));
    r.get("record_hz", c.teach.record_hz, aboveAndAtMost(0.0, 1000.0));
    if (c.teach.record_hz > c.camera.fps) r.fail("record_hz", "must not exceed camera.fps");
    r.finish();
  }
  {
    YamlReader r = root.section("log");
    r.get("level", c.log.level, oneOf({"trace", "debug", "info", "warn", "error", "critical", "off"}));
    r.get("sink", c.log.sink, oneOf({"auto", "console", "journal"}));
    r.get("file", c.log.file);
    r.get("file_max_mb", c.log.file_max_mb, inRange(1, 1024));
    r.get("file_count", c.log.file_count, inRange(1, 100));
    r.get("async", c.log.async);
    r.finish();
  }
  root.finish();
  return c;
}

DaemonConfig loadConfig(const std::string& path) {
  YamlReader root = YamlReader::fromFile(path);
  DaemonConfig c = readConfig(root);
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  c.source_name = path;
  c.source_text = text.str();
  return c;
}

DaemonConfig parseConfig(const std::string& yaml_text, const std::string& name) {
  YamlReader root = YamlReader::fromString(yaml_text, name);
  DaemonConfig c = readConfig(root);
  c.source_name = name;
  c.source_text = yaml_text;
  return c;
}

}  // namespace linenav::core
