// SPDX-License-Identifier: MIT
// Rendering the status snapshot as JSON, as chronyc-like text and as one line.
#include "linenav/pipeline/runtime/status.hpp"

#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace linenav::pipeline {

RobotStatus robotStatus(const pioneer::RobotState& r) noexcept {
  RobotStatus s;
  s.connected = r.link != pioneer::LinkState::kDisconnected;
  s.link_ok = r.link == pioneer::LinkState::kConnected;
  s.motors_enabled = r.motors_enabled;
  s.stalled = r.left_stall || r.right_stall;
  s.estop_pressed = r.estop_latched;
  s.battery_v = r.battery_v;
  s.v = r.v;
  s.omega = r.omega;
  s.x = r.pose.x;
  s.y = r.pose.y;
  s.theta = r.pose.theta;
  s.front_bumpers = r.front_bumpers;
  s.rear_bumpers = r.rear_bumpers;
  s.malformed_sonar = r.malformed_sonar;
  return s;
}

namespace {

std::string ms(const LatencySummary& l) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "last %.1f ms, p50 %.1f ms, p99 %.1f ms, max %.1f ms", l.last_s * 1e3,
                l.p50_s * 1e3, l.p99_s * 1e3, l.max_s * 1e3);
  return buf;
}

std::string num(double v, const char* fmt) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

}  // namespace

nlohmann::json toJson(const StatusSnapshot& s) {
  nlohmann::json stages = nlohmann::json::object();
  for (std::size_t i = 0; i < kStageCount; ++i) stages[toString(static_cast<Stage>(i))] = s.stages[i];
  nlohmann::json j = {
      {"mode", toString(s.mode)},
      {"map", s.map},
      {"recording", s.recording},
      {"last_event", s.last_event},
      {"nav_state", s.nav_state ? toString(*s.nav_state) : ""},
      {"key_images", s.key_images},
      {"key_P", s.key_P},
      {"key_N", s.key_N},
      {"key_NN", s.key_NN},
      {"route", s.route},
      {"node_P", s.node_P},
      {"node_N", s.node_N},
      {"node_NN", s.node_NN},
      {"matches_a_N", s.matches_a_N},
      {"matches_a_N_NN", s.matches_a_N_NN},
      {"v", s.v},
      {"omega", s.omega},
      {"stages", stages},
      {"end_to_end", s.end_to_end},
      {"frames", s.frames},
      {"commands_sent", s.commands_sent},
      {"deadline_misses", s.deadline_misses},
      {"consecutive_misses", s.consecutive_misses},
      {"drops", s.drops},
      {"skipped", s.skipped},
      {"localization_losses", s.localization_losses},
      {"bridging", s.bridging},
      {"bridges", s.bridges},
      {"hold", s.hold},
      {"lost_while_obstructed", s.lost_while_obstructed},
      {"estop", s.estop},
      {"estop_reason", toString(s.estop_reason)},
      {"estop_detail", s.estop_detail},
      {"estop_date", s.estop_date},
      {"armed", s.armed},
      {"healthy", s.healthy},
      {"robot", s.robot},
      {"uptime_s", s.uptime_s},
  };
  if (s.obstacle.present) j["obstacle"] = s.obstacle;
  if (s.sim.present) j["sim"] = s.sim;
  if (s.server.present) j["server"] = s.server;
  return j;
}

StatusSnapshot fromJson(const nlohmann::json& j) {
  StatusSnapshot s;
  if (const std::string mode = j.value("mode", std::string(toString(RunMode::idle))); !mode.empty()) {
    const std::optional<RunMode> m = kRunModeNames.parse(mode);
    if (!m) throw std::runtime_error("status: mode = '" + mode + "': not a mode this client knows");
    s.mode = *m;
  }
  s.map = j.value("map", "");
  s.recording = j.value("recording", "");
  s.last_event = j.value("last_event", "");
  if (const std::string nav = j.value("nav_state", ""); !nav.empty()) {
    s.nav_state = core::kNavStateNames.parse(nav);
    if (!s.nav_state) throw std::runtime_error("status: nav_state = '" + nav + "': not a state this client knows");
  }
  s.key_images = j.value("key_images", 0);
  s.key_P = j.value("key_P", -1);
  s.key_N = j.value("key_N", -1);
  s.key_NN = j.value("key_NN", -1);
  s.route = j.value("route", "");
  s.node_P = j.value("node_P", -1);
  s.node_N = j.value("node_N", -1);
  s.node_NN = j.value("node_NN", -1);
  s.matches_a_N = j.value("matches_a_N", 0);
  s.matches_a_N_NN = j.value("matches_a_N_NN", 0);
  s.v = j.value("v", 0.0);
  s.omega = j.value("omega", 0.0);
  if (j.contains("stages")) {
    for (std::size_t i = 0; i < kStageCount; ++i) {
      const char* name = toString(static_cast<Stage>(i));
      if (j["stages"].contains(name)) s.stages[i] = j["stages"][name].get<LatencySummary>();
    }
  }
  if (j.contains("end_to_end")) s.end_to_end = j["end_to_end"].get<LatencySummary>();
  s.frames = j.value("frames", std::uint64_t{0});
  s.commands_sent = j.value("commands_sent", std::uint64_t{0});
  s.deadline_misses = j.value("deadline_misses", std::uint64_t{0});
  s.consecutive_misses = j.value("consecutive_misses", 0);
  s.drops = j.value("drops", std::uint64_t{0});
  s.skipped = j.value("skipped", std::uint64_t{0});
  s.localization_losses = j.value("localization_losses", std::uint64_t{0});
  s.bridging = j.value("bridging", false);
  s.bridges = j.value("bridges", 0);
  s.hold = j.value("hold", false);
  s.lost_while_obstructed = j.value("lost_while_obstructed", false);
  s.estop = j.value("estop", false);
  s.estop_reason = faultReasonFromString(j.value("estop_reason", "none")).value_or(FaultReason::unknown);
  s.estop_detail = j.value("estop_detail", "");
  s.estop_date = j.value("estop_date", "");
  s.armed = j.value("armed", false);
  s.healthy = j.value("healthy", true);
  if (j.contains("robot") && j["robot"].is_object()) s.robot = j["robot"].get<RobotStatus>();
  if (j.contains("obstacle") && j["obstacle"].is_object()) {
    s.obstacle = j["obstacle"].get<ObstacleStatusView>();
    s.obstacle.present = true;
  }
  if (j.contains("sim") && j["sim"].is_object()) {
    s.sim = j["sim"].get<SimTruthStatus>();
    s.sim.present = true;
  }
  if (j.contains("server") && j["server"].is_object()) {
    s.server = j["server"].get<ServerStatus>();
    s.server.present = true;
  }
  s.uptime_s = j.value("uptime_s", 0.0);
  return s;
}

std::string toText(const StatusSnapshot& s) {
  std::ostringstream out;
  auto line = [&out](const std::string& key, const std::string& value) {
    char buf[24];
    std::snprintf(buf, sizeof(buf), "%-20s", key.c_str());
    out << buf << ": " << value << "\n";
  };
  line("Mode", toString(s.mode));
  if (!s.map.empty()) line("Map", s.map);
  if (!s.recording.empty()) line("Recording", s.recording);
  if (!s.last_event.empty()) line("Last event", s.last_event);
  line("Navigation",
       std::string(s.nav_state ? toString(*s.nav_state) : "-") + (s.bridging ? " (bridging a loss in a turn)" : "") +
           (s.lost_while_obstructed ? " (the view may be hidden by the obstacle: waiting, no latch)" : "") +
           ", localization lost " + std::to_string(s.localization_losses) + " times, " + std::to_string(s.bridges) +
           " bridges");
  if (!s.route.empty()) line("Route", s.route);
  line("Key images", std::to_string(s.key_images) + " (P " + std::to_string(s.key_P) + ", N " +
                         std::to_string(s.key_N) + ", NN " + std::to_string(s.key_NN) + ")" +
                         (s.route.empty() ? ""
                                          : "; map nodes P " + std::to_string(s.node_P) + ", N " +
                                                std::to_string(s.node_N) + ", NN " + std::to_string(s.node_NN)));
  line("Matches", "n(a,N) " + std::to_string(s.matches_a_N) + ", n(a,N,NN) " + std::to_string(s.matches_a_N_NN));
  line("Velocity", num(s.v, "%.3f m/s") + ", omega " + num(s.omega, "%.3f rad/s") + " (navigator)");
  line("Robot velocity", num(s.robot.v, "%.3f m/s") + ", omega " + num(s.robot.omega, "%.3f rad/s") + " (measured)");
  for (std::size_t i = 0; i < kStageCount; ++i) {
    line(std::string("Latency ") + toString(static_cast<Stage>(i)), ms(s.stages[i]));
  }
  line("Latency end-to-end", ms(s.end_to_end));
  line("Frames", std::to_string(s.frames) + ", commands sent " + std::to_string(s.commands_sent));
  line("Deadline misses", std::to_string(s.deadline_misses) + " (" + std::to_string(s.consecutive_misses) +
                              " in a row)");
  line("Drops", std::to_string(s.drops) + ", stale skipped " + std::to_string(s.skipped));
  line("E-stop", s.estop ? "LATCHED: " + std::string(toString(s.estop_reason)) +
                               (s.estop_detail.empty() ? "" : " (" + s.estop_detail + ")") +
                               (s.estop_date.empty() ? "" : " at " + s.estop_date)
                         : std::string(s.hold ? "released, holding" : "released"));
  line("Motion", s.armed ? "commanded (teach or repeat)" : "none commanded");
  line("Pipeline", s.healthy ? "healthy" : "UNHEALTHY");
  line("Robot", !s.robot.connected ? std::string("not connected")
                                   : s.robot.port + (s.robot.link_ok ? ", link ok" : ", LINK LOST"));
  line("Robot battery", num(s.robot.battery_v, "%.1f V"));
  line("Robot motors", std::string(s.robot.motors_enabled ? "enabled" : "disabled") +
                           (s.robot.stalled ? ", STALLED" : "") + (s.robot.estop_pressed ? ", e-stop pressed" : ""));
  if (s.robot.front_bumpers != 0 || s.robot.rear_bumpers != 0) {
    line("Robot bumpers", std::string(s.robot.front_bumpers != 0 ? "FRONT pressed" : "") +
                              (s.robot.front_bumpers != 0 && s.robot.rear_bumpers != 0 ? ", " : "") +
                              (s.robot.rear_bumpers != 0 ? "REAR pressed" : ""));
  }
  if (s.obstacle.present) {
    const ObstacleStatusView& o = s.obstacle;
    std::string text = toString(o.state);
    if (o.state == core::ObstacleState::blocked) {
      text = "BLOCKED: " + std::string(toString(o.reason)) + " for " + num(o.blocked_s, "%.1f s");
      if (o.clear_s > 0.0) text += ", clear " + num(o.clear_s, "%.1f s");
    } else if (o.state == core::ObstacleState::slowing) {
      text = "slowing to " + num(o.speed_factor * 100.0, "%.0f%%");
    }
    if (o.resuming) text += ", resuming";
    if (o.transducer >= 0) {
      text += "; nearest " + num(o.nearest_range_m, "%.2f m") + " (sonar " + std::to_string(o.transducer) +
              ", free way " + num(o.nearest_gap_m, "%.2f m") + ")";
    }
    line("Obstacles", text);
    line("Sonar", std::to_string(o.readings) + " readings, " + std::to_string(o.garbage_readings) + " garbage, " +
                      std::to_string(s.robot.malformed_sonar) + " malformed; " + std::to_string(o.blocks) + " stops (" +
                      std::to_string(o.silent_blocks) + " for silent sonar)");
  }
  if (s.sim.present) {
    line("Simulated robot", "x " + num(s.sim.x, "%.3f") + " m, y " + num(s.sim.y, "%.3f") + " m, v " +
                                num(s.sim.v, "%.3f m/s") + ", omega " + num(s.sim.omega, "%.3f rad/s") + " (truth)");
  }
  if (s.server.present) {
    line("Control socket",
         std::to_string(s.server.clients) + " clients, " + std::to_string(s.server.requests) + " requests; closed: " +
             std::to_string(s.server.evicted) + " evicted, " + std::to_string(s.server.idle_closed) + " idle, " +
             std::to_string(s.server.slow_dropped) + " not reading, " + std::to_string(s.server.oversized) +
             " oversized; " + std::to_string(s.server.malformed) + " malformed, " + std::to_string(s.server.denied) +
             " denied, " + std::to_string(s.server.errors) + " errors");
  }
  line("Uptime", num(s.uptime_s, "%.1f s"));
  return out.str();
}

std::string oneLine(const StatusSnapshot& s) {
  std::string text = toString(s.mode);
  if (s.estop) text += ", E-STOP " + std::string(toString(s.estop_reason));
  if (s.obstacle.present && s.obstacle.state == core::ObstacleState::blocked) {
    text += ", blocked: " + std::string(toString(s.obstacle.reason));
  }
  text += ", key " + std::to_string(s.key_P) + "/" + std::to_string(s.key_N) + ", v " + num(s.v, "%.2f") +
          ", omega " + num(s.omega, "%.2f") + ", misses " + std::to_string(s.deadline_misses);
  return text;
}

}  // namespace linenav::pipeline
