// linenavctl: status and control client for linenavd over its Unix socket.
//   linenavctl status [--json]     Key : value lines (or the raw JSON)
//   linenavctl watch [--interval]  live refresh in the terminal
//   linenavctl estop               anyone who can open the socket
//   linenavctl release | idle | resume | teach DIR | repeat MAP   operators only
// Every step (connect, send, reply) has a timeout, and a failure says which step it was.
// DIR and MAP are resolved against the current directory before they are sent: the daemon
// has its own working directory and refuses relative paths.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "linenav/pipeline/runtime/control_client.hpp"
#include "linenav/pipeline/runtime/status.hpp"
#include "linenav/tools/common/tool_docs.hpp"

namespace {

using linenav::pipeline::ClientTimeouts;
using linenav::pipeline::ControlClient;
using nlohmann::json;

volatile std::sig_atomic_t g_stop = 0;

struct Call {
  ControlClient client;
  bool timing = false;

  json operator()(const json& request) {
    const json reply = client.request(request);
    if (timing) {
      const auto& t = client.lastTiming();
      std::fprintf(stderr, "linenavctl: %s: connect %.2f ms, send %.2f ms, reply %.2f ms, total %.2f ms\n",
                   request.value("cmd", "?").c_str(), t.connect_ms, t.send_ms, t.reply_ms, t.totalMs());
    }
    if (!reply.value("ok", false)) {
      throw std::runtime_error(reply.contains("error") && reply["error"].is_string() ? reply["error"].get<std::string>()
                                                                                     : std::string("request refused"));
    }
    return reply;
  }
};

std::string absolute(const std::string& path) {
  return std::filesystem::absolute(std::filesystem::path(path)).lexically_normal().string();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"linenavctl: status and control of linenavd"};
  std::string socket = "/run/linenav/linenavd.sock";
  ClientTimeouts timeouts;
  bool timing = false;
  app.add_option("-s,--socket", socket, "linenavd's control socket")->capture_default_str();
  app.add_option("--connect-timeout", timeouts.connect_s, "seconds to wait for the daemon to accept")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--timeout", timeouts.reply_s, "seconds to wait for the reply once the request is sent")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--timing", timing, "print how long connect, send and reply took (stderr)");
  app.require_subcommand(1);

  bool as_json = false;
  auto* status = app.add_subcommand("status", "Print the daemon's status");
  status->add_flag("--json", as_json, "one JSON object instead of Key : value lines");
  double interval = 0.5;
  auto* watch = app.add_subcommand("watch", "Refresh the status in the terminal until Ctrl-C");
  watch->add_option("--interval", interval, "seconds between refreshes")->capture_default_str();
  app.add_subcommand("estop", "Latch an emergency stop (motors off)");
  app.add_subcommand("release", "Release a latched emergency stop; the robot stays stopped (operator)");
  app.add_subcommand("idle", "Stop teaching or repeating; hold the robot (operator)");
  app.add_subcommand("resume", "Repeat the loaded map again, from initial localization (operator)");
  std::string dir;
  app.add_subcommand("teach", "Start teach mode, recording into DIR (operator)")->add_option("DIR", dir)->required();
  std::string map;
  app.add_subcommand("repeat", "Load MAP and repeat its path (operator)")->add_option("MAP", map)->required();

  // --version, exit codes in --help, "did you mean" (tools/common/cli.hpp).
  linenav::tools::finishCommandLine(app, linenav::tools::linenavctlDoc());
  if (const auto rc = linenav::tools::parseCommandLine(app, argc, argv)) return *rc;
  timeouts.send_s = timeouts.connect_s;
  Call call{ControlClient(socket, timeouts), timing};
  try {
    const std::string cmd = app.get_subcommands().front()->get_name();
    if (cmd == "status") {
      const json reply = call({{"cmd", "status"}});
      if (as_json) {
        std::cout << reply["status"].dump(-1, ' ', false, json::error_handler_t::replace) << "\n";
      } else {
        std::cout << linenav::pipeline::toText(linenav::pipeline::fromJson(reply["status"]));
      }
    } else if (cmd == "watch") {
      std::signal(SIGINT, [](int) { g_stop = 1; });
      const bool tty = ::isatty(STDOUT_FILENO) != 0;
      while (g_stop == 0) {
        const json reply = call({{"cmd", "status"}});
        if (tty) std::cout << "\x1b[H\x1b[2J";
        std::cout << linenav::pipeline::toText(linenav::pipeline::fromJson(reply["status"])) << std::flush;
        if (!tty) std::cout << "\n";
        std::this_thread::sleep_for(std::chrono::duration<double>(interval));
      }
    } else if (cmd == "teach") {
      const json reply = call({{"cmd", "teach"}, {"dir", absolute(dir)}});
      std::cout << reply.value("message", "teach mode") << "\n";
    } else if (cmd == "repeat") {
      const json reply = call({{"cmd", "repeat"}, {"map", absolute(map)}});
      std::cout << reply.value("message", "repeat mode") << "\n";
    } else {
      const json reply = call({{"cmd", cmd}});
      std::cout << reply.value("message", cmd + ": done") << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "linenavctl: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
