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
  nlohmann::json j = {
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
      {"estop_reason", toString(s.estop_reason)},
      {"estop_detail", s.estop_detail},
      {"estop_date", s.estop_date},
      {"armed", s.armed},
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
  if (s.sim.present) {
    j["sim"] = {{"x", s.sim.x},
                {"y", s.sim.y},
                {"theta", s.sim.theta},
                {"v", s.sim.v},
                {"omega", s.sim.omega},
                {"commanded_v", s.sim.commanded_v},
                {"commanded_omega", s.sim.commanded_omega},
                {"motors_enabled", s.sim.motors_enabled},
                {"estops", s.sim.estops},
                {"commands", s.sim.commands},
                {"last_estop_s", s.sim.last_estop_s}};
  }
  if (s.server.present) {
    j["server"] = {{"clients", s.server.clients},         {"accepted", s.server.accepted},
                   {"requests", s.server.requests},       {"evicted", s.server.evicted},
                   {"idle_closed", s.server.idle_closed}, {"slow_dropped", s.server.slow_dropped},
                   {"oversized", s.server.oversized},     {"malformed", s.server.malformed},
                   {"denied", s.server.denied},           {"busy", s.server.busy},
                   {"errors", s.server.errors},           {"fd_exhausted", s.server.fd_exhausted}};
  }
  return j;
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
  s.estop_reason = faultReasonFromString(j.value("estop_reason", "none")).value_or(FaultReason::unknown);
  s.estop_detail = j.value("estop_detail", "");
  s.estop_date = j.value("estop_date", "");
  s.armed = j.value("armed", false);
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
  if (j.contains("sim") && j["sim"].is_object()) {
    const nlohmann::json& m = j["sim"];
    s.sim.present = true;
    s.sim.x = m.value("x", 0.0);
    s.sim.y = m.value("y", 0.0);
    s.sim.theta = m.value("theta", 0.0);
    s.sim.v = m.value("v", 0.0);
    s.sim.omega = m.value("omega", 0.0);
    s.sim.commanded_v = m.value("commanded_v", 0.0);
    s.sim.commanded_omega = m.value("commanded_omega", 0.0);
    s.sim.motors_enabled = m.value("motors_enabled", false);
    s.sim.estops = m.value("estops", std::uint64_t{0});
    s.sim.commands = m.value("commands", std::uint64_t{0});
    s.sim.last_estop_s = m.value("last_estop_s", 0.0);
  }
  if (j.contains("server") && j["server"].is_object()) {
    const nlohmann::json& m = j["server"];
    s.server.present = true;
    s.server.clients = m.value("clients", 0);
    s.server.accepted = m.value("accepted", std::uint64_t{0});
    s.server.requests = m.value("requests", std::uint64_t{0});
    s.server.evicted = m.value("evicted", std::uint64_t{0});
    s.server.idle_closed = m.value("idle_closed", std::uint64_t{0});
    s.server.slow_dropped = m.value("slow_dropped", std::uint64_t{0});
    s.server.oversized = m.value("oversized", std::uint64_t{0});
    s.server.malformed = m.value("malformed", std::uint64_t{0});
    s.server.denied = m.value("denied", std::uint64_t{0});
    s.server.busy = m.value("busy", std::uint64_t{0});
    s.server.errors = m.value("errors", std::uint64_t{0});
    s.server.fd_exhausted = m.value("fd_exhausted", std::uint64_t{0});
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
  std::string text = s.mode;
  if (s.estop) text += ", E-STOP " + std::string(toString(s.estop_reason));
  text += ", key " + std::to_string(s.key_P) + "/" + std::to_string(s.key_N) + ", v " + num(s.v, "%.2f") +
          ", omega " + num(s.omega, "%.2f") + ", misses " + std::to_string(s.deadline_misses);
  return text;
}

}  // namespace linenav::pipeline
