// linenavctl: status and control client for linenavd over its Unix socket.
//   linenavctl status [--json]     Key : value lines (or the raw JSON)
//   linenavctl watch [--interval]  live refresh in the terminal
//   linenavctl estop | release | idle | teach DIR | repeat MAP
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "linenav/pipeline/runtime/control_socket.hpp"
#include "linenav/pipeline/runtime/status.hpp"
#include "linenav/tools/common/tool_docs.hpp"

namespace {

using linenav::pipeline::requestOnce;
using nlohmann::json;

volatile std::sig_atomic_t g_stop = 0;

json call(const std::string& socket, const json& request) {
  const json reply = requestOnce(socket, request);
  if (!reply.value("ok", false)) {
    throw std::runtime_error(reply.value("error", std::string("request refused")));
  }
  return reply;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"linenavctl: status and control of linenavd"};
  std::string socket = "/run/linenav/linenavd.sock";
  app.add_option("-s,--socket", socket, "linenavd's control socket")->capture_default_str();
  app.require_subcommand(1);

  bool as_json = false;
  auto* status = app.add_subcommand("status", "Print the daemon's status");
  status->add_flag("--json", as_json, "one JSON object instead of Key : value lines");
  double interval = 0.5;
  auto* watch = app.add_subcommand("watch", "Refresh the status in the terminal until Ctrl-C");
  watch->add_option("--interval", interval, "seconds between refreshes")->capture_default_str();
  app.add_subcommand("estop", "Latch an emergency stop (motors off)");
  app.add_subcommand("release", "Release a latched emergency stop");
  app.add_subcommand("idle", "Stop teaching or repeating; hold the robot");
  std::string dir;
  app.add_subcommand("teach", "Start teach mode, recording into DIR")->add_option("DIR", dir)->required();
  std::string map;
  app.add_subcommand("repeat", "Load MAP and repeat its path")->add_option("MAP", map)->required();

  // --version, exit codes in --help, "did you mean" (tools/common/cli.hpp).
  linenav::tools::finishCommandLine(app, linenav::tools::linenavctlDoc());
  if (const auto rc = linenav::tools::parseCommandLine(app, argc, argv)) return *rc;
  try {
    const std::string cmd = app.get_subcommands().front()->get_name();
    if (cmd == "status") {
      const json reply = call(socket, {{"cmd", "status"}});
      if (as_json) {
        std::cout << reply["status"].dump() << "\n";
      } else {
        std::cout << linenav::pipeline::toText(linenav::pipeline::fromJson(reply["status"]));
      }
    } else if (cmd == "watch") {
      std::signal(SIGINT, [](int) { g_stop = 1; });
      const bool tty = ::isatty(STDOUT_FILENO) != 0;
      while (g_stop == 0) {
        const json reply = call(socket, {{"cmd", "status"}});
        if (tty) std::cout << "\x1b[H\x1b[2J";
        std::cout << linenav::pipeline::toText(linenav::pipeline::fromJson(reply["status"])) << std::flush;
        if (!tty) std::cout << "\n";
        std::this_thread::sleep_for(std::chrono::duration<double>(interval));
      }
    } else if (cmd == "teach") {
      call(socket, {{"cmd", "teach"}, {"dir", dir}});
      std::cout << "teach mode: recording into " << dir << "\n";
    } else if (cmd == "repeat") {
      call(socket, {{"cmd", "repeat"}, {"map", map}});
      std::cout << "repeat mode: map " << map << "\n";
    } else {
      const json reply = call(socket, {{"cmd", cmd}});
      std::cout << reply.value("message", cmd + ": done") << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "linenavctl: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
