// SPDX-License-Identifier: MIT
// `linenav robot info PORT` and `linenav robot drive PORT --v 0.1 --w 0.2 --for 2s`: bring
// up a Pioneer (PORT = /dev/ttyS0, /dev/ttyUSB0 or tcp:HOST:PORT, or sim: for the simulated
// one on an in-process pty) with the real driver.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <thread>

#include "command.hpp"
#include "linenav/drivers/devices/simulated.hpp"
#include "linenav/drivers/pioneer/arcos_robot.hpp"

namespace linenav::tools {

namespace {

std::atomic<bool> g_interrupted{false};

void onSignal(int) { g_interrupted.store(true); }

// "2s", "500ms", "1.5" (seconds) -> seconds; throws CLI::ValidationError otherwise.
double parseDuration(const std::string& text) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  const std::string unit = text.substr(used);
  if (used == 0 || !(unit.empty() || unit == "s" || unit == "ms") || !(value > 0.0) || !std::isfinite(value)) {
    throw CLI::ValidationError("--for", "'" + text + "': expected a positive duration such as 2s, 500ms or 1.5");
  }
  return unit == "ms" ? value / 1000.0 : value;
}

void printState(const pioneer::RobotState& s) {
  std::printf("  pose: x %.3f m, y %.3f m, theta %.1f deg; v %.3f m/s, omega %.3f rad/s; battery %.1f V; motors %s\n",
              s.pose.x, s.pose.y, s.pose.theta * 180.0 / std::numbers::pi, s.v, s.omega, s.battery_v,
              s.motors_enabled ? "enabled" : "disabled");
}

struct RobotArgs {
  std::string port;
  int baud = 9600;
  double v = 0.0;
  double w = 0.0;
  std::string duration = "2s";
  bool vel2 = false;
  bool json = false;
};

nlohmann::json stateJson(const pioneer::RobotState& s) {
  return {{"pose", toJson(s.pose)},
          {"v", s.v},
          {"omega", s.omega},
          {"battery_v", s.battery_v},
          {"motors_enabled", s.motors_enabled}};
}

pioneer::ArcosOptions optionsFor(const RobotArgs& a, bool enable_motors) {
  pioneer::ArcosOptions o;
  o.baud = a.baud;
  o.enable_motors = enable_motors;
  o.use_vel2 = a.vel2;
  return o;
}

int runInfo(const RobotArgs& a) {
  std::unique_ptr<pioneer::Robot> robot_ptr;
  try {
    robot_ptr =
        devices::openRobot(a.port, optionsFor(a, false), devices::allDevices());  // info never turns the motors on
    robot_ptr->connect();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav robot info: %s\n", e.what());
    return kExitDevice;
  }
  pioneer::Robot& robot = *robot_ptr;
  const pioneer::RobotIdentity id = robot.identity();
  // ARCOS fires one transducer per array every 40 ms (by default) and a SIP carries only
  // the new readings: give the whole ring half a second to report.
  const int count = std::clamp(pioneer::modelFor(id.robot_class, id.subclass).sonar_count, 0, 32);
  const std::uint32_t ring = count == 32 ? ~0u : (1u << count) - 1u;
  const core::Timestamp sonar_wait = core::now() + std::chrono::milliseconds(500);
  while ((robot.state().sonar_seen & ring) != ring && core::now() < sonar_wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const pioneer::RobotState s = robot.state();
  if (a.json) {
    nlohmann::json sonar = nlohmann::json::array();
    for (std::size_t i = 0; i < pioneer::kStateSonar; ++i) {
      sonar.push_back((s.sonar_seen & (1u << i)) ? nlohmann::json(s.sonar_m[i]) : nlohmann::json(nullptr));
    }
    nlohmann::json j = stateJson(s);
    j.update({{"port", a.port},
              {"name", id.name},
              {"class", id.robot_class},
              {"subclass", id.subclass},
              {"model_known", id.model_known},
              {"stall", {{"left", s.left_stall}, {"right", s.right_stall}}},
              {"bumpers", {{"front", s.front_bumpers}, {"rear", s.rear_bumpers}}},
              {"sonar_m", sonar}});
    printJson(j);
    robot.disconnect();
    return 0;
  }
  std::printf("robot %s\n", a.port.c_str());
  std::printf("  name: %s\n  class: %s\n  subclass: %s%s\n", id.name.c_str(), id.robot_class.c_str(),
              id.subclass.c_str(), id.model_known ? "" : " (unknown model: P3-DX conversion factors assumed)");
  std::printf("  battery: %.1f V\n", s.battery_v);
  std::printf("  pose: x %.3f m, y %.3f m, theta %.1f deg\n", s.pose.x, s.pose.y,
              s.pose.theta * 180.0 / std::numbers::pi);
  std::printf("  motors: %s\n", s.motors_enabled ? "enabled" : "disabled");
  std::printf("  stall: left %s, right %s; bumpers: front 0x%02x, rear 0x%02x\n", s.left_stall ? "yes" : "no",
              s.right_stall ? "yes" : "no", s.front_bumpers, s.rear_bumpers);
  int sonars = 0;
  double nearest = 0.0;
  for (std::size_t i = 0; i < pioneer::kStateSonar; ++i) {
    if (s.sonar_seen & (1u << i)) {
      nearest = sonars == 0 ? s.sonar_m[i] : std::min(nearest, s.sonar_m[i]);
      ++sonars;
    }
  }
  if (sonars > 0) {
    std::printf("  sonar: %d readings, nearest %.2f m\n", sonars, nearest);
  } else {
    std::printf("  sonar: none reported\n");
  }
  robot.disconnect();
  return 0;
}

int runDrive(const RobotArgs& a) {
  const double seconds = parseDuration(a.duration);
  std::unique_ptr<pioneer::Robot> robot_ptr;
  try {
    robot_ptr = devices::openRobot(a.port, optionsFor(a, true), devices::allDevices());
    robot_ptr->connect();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav robot drive: %s\n", e.what());
    return kExitDevice;
  }
  pioneer::Robot& robot = *robot_ptr;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const pioneer::RobotState start = robot.state();
  if (!a.json)
    std::printf("driving %s at v %.3f m/s, omega %.3f rad/s for %.2f s (Ctrl-C stops)\n", a.port.c_str(), a.v, a.w,
                seconds);
  robot.command({a.v, a.w});
  const core::Timestamp end = core::now() + core::fromSeconds(seconds);
  core::Timestamp next_print = core::now();
  int rc = 0;
  while (core::now() < end && !g_interrupted.load()) {
    const pioneer::RobotState s = robot.state();
    if (s.link != pioneer::LinkState::kConnected) {
      std::fprintf(stderr, "linenav robot drive: link %s: %s\n", pioneer::toString(s.link), s.reason().c_str());
      rc = kExitDevice;
      break;
    }
    if (core::now() >= next_print && !a.json) {
      printState(s);
      next_print += std::chrono::milliseconds(500);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  robot.stop();
  // Let the controller decelerate before motors go off.
  const core::Timestamp settle = core::now() + std::chrono::seconds(3);
  while (core::now() < settle && rc == 0) {
    const pioneer::RobotState s = robot.state();
    if (s.link != pioneer::LinkState::kConnected || (s.left_wheel == 0.0 && s.right_wheel == 0.0)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const pioneer::RobotState s = robot.state();
  const double moved = std::hypot(s.pose.x - start.pose.x, s.pose.y - start.pose.y);
  if (a.json) {
    nlohmann::json j = stateJson(s);
    j.update({{"port", a.port},
              {"requested", {{"v", a.v}, {"omega", a.w}, {"seconds", seconds}}},
              {"completed", rc == 0 && !g_interrupted.load()},
              {"moved_m", moved},
              {"sips", s.sips},
              {"bad_packets", s.bad_packets}});
    printJson(j);
  } else {
    printState(s);
    std::printf("  moved %.3f m; %llu SIPs, %llu bad packets dropped\n", moved, static_cast<unsigned long long>(s.sips),
                static_cast<unsigned long long>(s.bad_packets));
  }
  robot.disconnect();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return rc;
}

}  // namespace

void register_robot(CLI::App& app) {
  CLI::App& group = commandGroup(app, "robot", "Bring up a Pioneer over ARCOS (serial port or tcp:HOST:PORT)");
  auto args = std::make_shared<RobotArgs>();

  auto* info = group.add_subcommand("info", "Connect and print name, class, subclass, battery, pose, motor state");
  info->add_option("PORT", args->port, "/dev/ttyS0, /dev/ttyUSB0, tcp:HOST:PORT or sim:")->required();
  info->add_option("--baud", args->baud, "serial baud rate")->capture_default_str();
  addJsonFlag(info, args->json);
  info->callback([args] {
    const int rc = runInfo(*args);
    if (rc != 0) exitWith(rc);
  });

  auto* drive = group.add_subcommand("drive", "Drive at (v, omega) for a while, then stop and disconnect");
  drive->add_option("PORT", args->port, "/dev/ttyS0, /dev/ttyUSB0, tcp:HOST:PORT or sim:")->required();
  drive->add_option("--v", args->v, "forward speed, m/s")->capture_default_str();
  drive->add_option("--w", args->w, "yaw rate, rad/s")->capture_default_str();
  drive->add_option("--for", args->duration, "how long: 2s, 500ms, 1.5")->capture_default_str();
  drive->add_option("--baud", args->baud, "serial baud rate")->capture_default_str();
  drive->add_flag("--vel2", args->vel2, "send wheel speeds (VEL2) instead of VEL + RVEL");
  addJsonFlag(drive, args->json);
  drive->callback([args] {
    const int rc = runDrive(*args);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
