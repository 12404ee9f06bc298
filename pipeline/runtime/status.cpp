// Rendering the status snapshot as JSON, as chronyc-like text and as one line.
#include "linenav/pipeline/runtime/status.hpp"

#include <cstdio>
#include <sstream>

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
  return s;
}

namespace {

nlohmann::json latencyJson(const LatencySummary& l) {
  return {{"last_s", l.last_s}, {"p50_s", l.p50_s}, {"p99_s", l.p99_s}, {"max_s", l.max_s}, {"count", l.count}};
}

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
  for (std::size_t i = 0; i < kStageCount; ++i) stages[toString(static_cast<Stage>(i))] = latencyJson(s.stages[i]);
  return {
      {"mode", s.mode},
      {"map", s.map},
      {"recording", s.recording},
      {"last_event", s.last_event},
      {"nav_state", s.nav_state},
      {"key_images", s.key_images},
      {"key_P", s.key_P},
      {"key_N", s.key_N},
      {"key_NN", s.key_NN},
      {"matches_a_N", s.matches_a_N},
      {"matches_a_N_NN", s.matches_a_N_NN},
      {"v", s.v},
      {"omega", s.omega},
      {"stages", stages},
      {"end_to_end", latencyJson(s.end_to_end)},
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
      {"estop", s.estop},
      {"estop_reason", s.estop_reason},
      {"estop_detail", s.estop_detail},
      {"healthy", s.healthy},
      {"robot",
       {{"connected", s.robot.connected},
        {"link_ok", s.robot.link_ok},
        {"motors_enabled", s.robot.motors_enabled},
        {"stalled", s.robot.stalled},
        {"estop_pressed", s.robot.estop_pressed},
        {"battery_v", s.robot.battery_v},
        {"v", s.robot.v},
        {"omega", s.robot.omega},
        {"x", s.robot.x},
        {"y", s.robot.y},
        {"theta", s.robot.theta},
        {"port", s.robot.port}}},
      {"uptime_s", s.uptime_s},
  };
}

StatusSnapshot fromJson(const nlohmann::json& j) {
  StatusSnapshot s;
  s.mode = j.value("mode", "");
  s.map = j.value("map", "");
  s.recording = j.value("recording", "");
  s.last_event = j.value("last_event", "");
  s.nav_state = j.value("nav_state", "");
  s.key_images = j.value("key_images", 0);
  s.key_P = j.value("key_P", -1);
  s.key_N = j.value("key_N", -1);
  s.key_NN = j.value("key_NN", -1);
  s.matches_a_N = j.value("matches_a_N", 0);
  s.matches_a_N_NN = j.value("matches_a_N_NN", 0);
  s.v = j.value("v", 0.0);
  s.omega = j.value("omega", 0.0);
  auto lat = [](const nlohmann::json& l) {
    LatencySummary out;
    out.last_s = l.value("last_s", 0.0);
    out.p50_s = l.value("p50_s", 0.0);
    out.p99_s = l.value("p99_s", 0.0);
    out.max_s = l.value("max_s", 0.0);
    out.count = l.value("count", std::uint64_t{0});
    return out;
  };
  if (j.contains("stages")) {
    for (std::size_t i = 0; i < kStageCount; ++i) {
      const char* name = toString(static_cast<Stage>(i));
      if (j["stages"].contains(name)) s.stages[i] = lat(j["stages"][name]);
    }
  }
  if (j.contains("end_to_end")) s.end_to_end = lat(j["end_to_end"]);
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
  s.estop = j.value("estop", false);
  s.estop_reason = j.value("estop_reason", "none");
  s.estop_detail = j.value("estop_detail", "");
  s.healthy = j.value("healthy", true);
  if (j.contains("robot")) {
    const nlohmann::json& r = j["robot"];
    s.robot.connected = r.value("connected", false);
    s.robot.link_ok = r.value("link_ok", false);
    s.robot.motors_enabled = r.value("motors_enabled", false);
    s.robot.stalled = r.value("stalled", false);
    s.robot.estop_pressed = r.value("estop_pressed", false);
    s.robot.battery_v = r.value("battery_v", 0.0);
    s.robot.v = r.value("v", 0.0);
    s.robot.omega = r.value("omega", 0.0);
    s.robot.x = r.value("x", 0.0);
    s.robot.y = r.value("y", 0.0);
    s.robot.theta = r.value("theta", 0.0);
    s.robot.port = r.value("port", "");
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
  line("Mode", s.mode);
  if (!s.map.empty()) line("Map", s.map);
  if (!s.recording.empty()) line("Recording", s.recording);
  if (!s.last_event.empty()) line("Last event", s.last_event);
  line("Navigation", (s.nav_state.empty() ? "-" : s.nav_state) + (s.bridging ? " (bridging a loss in a turn)" : "") +
                         ", localization lost " + std::to_string(s.localization_losses) + " times, " +
                         std::to_string(s.bridges) + " bridges");
  line("Key images", std::to_string(s.key_images) + " (P " + std::to_string(s.key_P) + ", N " +
                         std::to_string(s.key_N) + ", NN " + std::to_string(s.key_NN) + ")");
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
  line("E-stop", s.estop ? "LATCHED: " + s.estop_reason + (s.estop_detail.empty() ? "" : " (" + s.estop_detail + ")")
                         : std::string(s.hold ? "released, holding" : "released"));
  line("Pipeline", s.healthy ? "healthy" : "UNHEALTHY");
  line("Robot", !s.robot.connected ? std::string("not connected")
                                   : s.robot.port + (s.robot.link_ok ? ", link ok" : ", LINK LOST"));
  line("Robot battery", num(s.robot.battery_v, "%.1f V"));
  line("Robot motors", std::string(s.robot.motors_enabled ? "enabled" : "disabled") +
                           (s.robot.stalled ? ", STALLED" : "") + (s.robot.estop_pressed ? ", e-stop pressed" : ""));
  line("Uptime", num(s.uptime_s, "%.1f s"));
  return out.str();
}

std::string oneLine(const StatusSnapshot& s) {
  std::string text = s.mode;
  if (s.estop) text += ", E-STOP " + s.estop_reason;
  text += ", key " + std::to_string(s.key_P) + "/" + std::to_string(s.key_N) + ", v " + num(s.v, "%.2f") +
          ", omega " + num(s.omega, "%.2f") + ", misses " + std::to_string(s.deadline_misses);
  return text;
}

}  // namespace linenav::pipeline
