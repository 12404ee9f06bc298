// SPDX-License-Identifier: MIT
// `linenav sim robot --listen tcp:127.0.0.1:PORT` or `--pty LINK`: run the simulated
// Pioneer on its own until interrupted, for bringing up tools against it.
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "command.hpp"
#include "linenav/drivers/pioneer/transport.hpp"
#include "linenav/drivers/sim/pioneer/sim_pioneer.hpp"

namespace linenav::tools {

namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop.store(true); }

struct SimRobotArgs {
  std::string listen;
  std::string pty;
  std::string name = "linenav-sim";
  std::string subclass = "p3dx-sh";
  double watchdog_s = 2.0;
  double battery_v = 12.8;
  bool json = false;
};

int runSimRobot(const SimRobotArgs& a) {
  if (a.listen.empty() == a.pty.empty()) {
    std::fprintf(stderr, "linenav sim robot: give exactly one of --listen tcp:HOST:PORT or --pty LINK\n");
    return kExitUsage;
  }
  if (!(a.watchdog_s > 0.0)) {
    std::fprintf(stderr, "linenav sim robot: --watchdog = %g: must be > 0 s\n", a.watchdog_s);
    return kExitUsage;
  }
  sim::SimPioneerOptions o;
  o.name = a.name;
  o.subclass = a.subclass;
  o.watchdog = core::fromSeconds(a.watchdog_s);
  o.battery_v = a.battery_v;
  std::unique_ptr<sim::SimulatedPioneer> sim;
  try {
    if (!a.listen.empty()) {
      const pioneer::TcpAddress addr = pioneer::parseTcpAddress(a.listen);
      sim = sim::SimulatedPioneer::onTcp(addr.host, addr.port, o);
    } else {
      sim = sim::SimulatedPioneer::onPty(a.pty, o);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav sim robot: %s\n", e.what());
    return 1;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  if (a.json) {
    printJson({{"event", "ready"},
               {"address", sim->address()},
               {"pty", a.pty.empty() ? nlohmann::json(nullptr) : nlohmann::json(sim->slavePath())},
               {"link", a.pty.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.pty)}});
  } else if (a.pty.empty()) {
    std::printf("simulated Pioneer listening on %s\n", sim->address().c_str());
  } else {
    std::printf("simulated Pioneer on %s -> %s\n", sim->address().c_str(), sim->slavePath().c_str());
  }
  std::fflush(stdout);
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const sim::SimTruth t = sim->truth();
  if (a.json) {
    printJson({{"event", "stopped"},
               {"sessions", t.sessions},
               {"sips_sent", t.sips_sent},
               {"commands", t.commands},
               {"watchdog_stops", t.watchdog_trips}});
    return 0;
  }
  std::printf("simulated Pioneer stopped: %llu sessions, %llu SIPs sent, %llu commands, %llu watchdog stops\n",
              static_cast<unsigned long long>(t.sessions), static_cast<unsigned long long>(t.sips_sent),
              static_cast<unsigned long long>(t.commands), static_cast<unsigned long long>(t.watchdog_trips));
  return 0;
}

}  // namespace

void register_sim_robot(CLI::App& app) {
  CLI::App& group = commandGroup(app, "sim", "Simulated devices and world");
  auto args = std::make_shared<SimRobotArgs>();
  auto* cmd = group.add_subcommand("robot", "Run the simulated Pioneer (ARCOS on TCP or a pty) until interrupted");
  cmd->add_option("--listen", args->listen, "tcp:HOST:PORT to listen on (port 0: any free port, printed)");
  cmd->add_option("--pty", args->pty, "create a pty and a symlink LINK to its slave side");
  cmd->add_option("--name", args->name, "robot name in the SYNC2 reply")->capture_default_str();
  cmd->add_option("--subclass", args->subclass, "robot subclass in the SYNC2 reply")->capture_default_str();
  cmd->add_option("--watchdog", args->watchdog_s, "seconds without a command before the wheels stop")
      ->capture_default_str();
  cmd->add_option("--battery", args->battery_v, "reported battery voltage, V")->capture_default_str();
  cmd->add_flag("--json", args->json, "one JSON line when listening and one when stopped, instead of text");
  cmd->callback([args] {
    const int rc = runSimRobot(*args);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
