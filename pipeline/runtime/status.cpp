// Rendering the status snapshot as JSON, as chronyc-like text and as one line.
#include "linenav/pipeline/runtime/status.hpp"

#include <cstdio>
#include <sstream>

namespace linenav::pipeline {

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
        {"x", s.robot.x},
        {"y", s.robot.y},
        {"theta", s.robot.theta},
        {"port", s.robot.port}}},
      {"uptime_s", s.uptime_s},
  };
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
  line("Navigation", s.nav_state.empty() ? "-" : s.nav_state);
  line("Key images", std::to_string(s.key_images) + " (P " + std::to_string(s.key_P) + ", N " +
                         std::to_string(s.key_N) + ", NN " + std::to_string(s.key_NN) + ")");
  line("Matches", "n(a,N) " + std::to_string(s.matches_a_N) + ", n(a,N,NN) " + std::to_string(s.matches_a_N_NN));
  line("Velocity", num(s.v, "%.3f m/s") + ", omega " + num(s.omega, "%.3f rad/s"));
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
