// SPDX-License-Identifier: MIT
// linenavd: the navigation daemon. Loads and validates its configuration (a bad key stops
// it with a message naming the key), opens the camera and the robot named there, and runs
// pipeline::Daemon (idle, paused, teach, repeat; the persistent e-stop latch) behind the
// control socket. Nothing moves until an operator asks: with navigation.map set the map is
// loaded and the daemon waits, paused, for `linenavctl resume`. Under systemd it is
// Type=notify: READY=1 once serving, WATCHDOG=1 from the pipeline watchdog only while it
// judges the pipeline healthy.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>

#include "linenav/core/config.hpp"
#include "linenav/core/log.hpp"
#include "linenav/core/thread.hpp"
#include "linenav/drivers/devices/check.hpp"
#include "linenav/drivers/devices/simulated.hpp"
#include "linenav/pipeline/runtime/control_socket.hpp"
#include "linenav/pipeline/runtime/daemon.hpp"
#include "linenav/tools/common/tool_docs.hpp"

namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop.store(true); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"linenavd: line-segment visual navigation daemon"};
  std::string config_path = "/etc/linenav/linenavd.yaml";
  bool check_only = false;
  app.add_option("-c,--config", config_path, "configuration file")->capture_default_str();
  app.add_flag("--check", check_only, "validate the configuration and exit");
  // --version, exit codes in --help, "did you mean" (tools/common/cli.hpp).
  linenav::tools::finishCommandLine(app, linenav::tools::linenavdDoc());
  if (const auto rc = linenav::tools::parseCommandLine(app, argc, argv)) return *rc;

  linenav::core::DaemonConfig config;
  try {
    config = check_only ? linenav::devices::checkConfigFile(config_path, linenav::devices::allDevices())
                        : linenav::core::loadConfig(config_path);
  } catch (const linenav::core::ConfigError& e) {
    std::cerr << "linenavd: " << e.what() << "\n";
    return 2;
  }
  if (check_only) {
    std::cout << "linenavd: " << config_path << " is valid\n";
    return 0;
  }
  linenav::core::LogOptions log;
  log.level = config.log.level;
  log.sink = config.log.sink;
  log.file = config.log.file;
  log.file_max_mb = config.log.file_max_mb;
  log.file_count = config.log.file_count;
  log.async = config.log.async;
  log.name = "linenavd";
  linenav::core::setupLogging(log);
  if (config.pipeline.lock_memory) {
    const auto mem = linenav::core::lockMemory();
    if (!mem.locked) spdlog::warn("{}", mem.warning);
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  try {
    const auto& p = config.pipeline;
    const bool stages_realtime =
        p.acquire.priority || p.extract.priority || p.match.priority || p.control.priority || p.watchdog.priority;
    if (stages_realtime && !config.robot.io_thread.priority) {
      spdlog::warn(
          "robot.io_thread.priority is not set: the thread that writes to the robot runs below the "
          "real-time stages");
    }
    // The real drivers and the simulated devices' schemes (sim:WORLD, sim:, teach.driver = path).
    linenav::pipeline::Daemon daemon(config, linenav::devices::openDevices(config, linenav::devices::allDevices()));
    linenav::pipeline::ControlServer server(
        config.status.socket,
        [&daemon](const nlohmann::json& req, const linenav::pipeline::Peer& peer) { return daemon.handle(req, peer); },
        linenav::pipeline::controlServerOptions(config, daemon.access()));
    daemon.setServerStats([&server] { return server.stats(); });
    sd_notify(0, "READY=1");
    std::string roots;
    for (const std::string& r : daemon.access().roots()) roots += (roots.empty() ? "" : ":") + r;
    spdlog::info("linenavd ready; control socket {} (mode {}); operators: {}; teach and repeat under {}",
                 config.status.socket, config.status.socket_mode, daemon.access().operators(),
                 roots.empty() ? std::string("(none)") : roots);
    while (!g_stop.load()) {
      linenav::core::sleepUntil(linenav::core::now() + std::chrono::milliseconds(500));
      const linenav::pipeline::StatusSnapshot s = daemon.status();
      sd_notifyf(0, "STATUS=%s", linenav::pipeline::oneLine(s).c_str());
      // In repeat the pipeline's watchdog thread pets systemd; otherwise the daemon does.
      if (daemon.healthy() && s.mode != linenav::pipeline::RunMode::repeat) sd_notify(0, "WATCHDOG=1");
    }
    sd_notify(0, "STOPPING=1");
    spdlog::info("linenavd stopping");
    daemon.setServerStats({});
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    std::cerr << "linenavd: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
