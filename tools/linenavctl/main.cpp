// SPDX-License-Identifier: MIT
// linenavctl: status and control client for linenavd over its Unix socket.
//   linenavctl status [--json]     Key : value lines (or the raw JSON)
//   linenavctl watch [--interval]  live refresh in the terminal
//   linenavctl estop               anyone who can open the socket
//   linenavctl release | idle | resume | teach DIR | repeat MAP   operators only
//   linenavctl repeat MAP --route NAME | --to KEY [--from KEY]      a planned route of a map of
//                                  several routes (`linenav map route` shows the plan)
//   linenavctl view [--out DIR] [--frames N] [--json]   the live view's URLs and counters, or
//                                  N frames of its MJPEG stream saved as DIR/frame_NNNNNN.jpg
//                                  (JPEG bytes as the daemon drew them: no OpenCV here)
// Every step (connect, send, reply) has a timeout, and a failure says which step it was.
// DIR and MAP are resolved against the current directory before they are sent: the daemon
// has its own working directory and refuses relative paths.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <thread>

#include "linenav/pipeline/runtime/control_client.hpp"
#include "linenav/pipeline/runtime/status.hpp"
#include "linenav/pipeline/runtime/view_client.hpp"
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

// N frames of the live view's stream into dir, each written to a temporary name and renamed,
// so a reader of dir never sees half a JPEG.
int saveFrames(const json& view, const std::string& dir, int frames, double timeout_s) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const std::string url = view.value("stream", std::string());
  linenav::pipeline::MjpegReader reader(linenav::pipeline::parseHttpUrl(url), timeout_s);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t bytes = 0;
  for (int i = 1; i <= frames; ++i) {
    const std::string jpeg = reader.next();
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.jpg", i);
    const fs::path path = fs::path(dir) / name;
    const fs::path tmp = fs::path(dir) / (std::string(".") + name + ".tmp");
    {
      std::FILE* f = std::fopen(tmp.c_str(), "wb");
      if (f == nullptr) throw std::runtime_error(tmp.string() + ": " + std::strerror(errno));
      const bool ok = std::fwrite(jpeg.data(), 1, jpeg.size(), f) == jpeg.size();
      if (std::fclose(f) != 0 || !ok) throw std::runtime_error(tmp.string() + ": write failed");
    }
    fs::rename(tmp, path);
    bytes += jpeg.size();
    if (g_stop != 0) {
      frames = i;
      break;
    }
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%d frames from %s into %s in %.2f s (%.1f frames/s, %zu bytes)\n", frames, url.c_str(), dir.c_str(), s,
              s > 0.0 ? frames / s : 0.0, bytes);
  return 0;
}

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
  std::string route;
  int to = -1;
  int from = -1;
  auto* repeat = app.add_subcommand("repeat", "Load MAP and repeat its path (operator)");
  repeat->add_option("MAP", map)->required();
  auto* by_name =
      repeat->add_option("--route", route, "follow the taught route of this name (a map of several routes)");
  repeat->add_option("--to", to, "or: the shortest taught path to this key image")->excludes(by_name);
  repeat->add_option("--from", from, "plan from this key image (default 0)");
  std::string view_out;
  int view_frames = 10;
  auto* view = app.add_subcommand(
      "view", "The live view: its URLs (open the stream in a browser or ffplay) and counters, or save frames");
  view->add_option("--out", view_out, "save frames of the stream into this directory (frame_NNNNNN.jpg)");
  view->add_option("--frames", view_frames, "how many frames --out saves")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  view->add_flag("--json", as_json, "the daemon's view reply as one JSON object");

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
    } else if (cmd == "view") {
      const json reply = call({{"cmd", "view"}});
      const json& v = reply.at("view");
      if (!view_out.empty()) {
        std::signal(SIGINT, [](int) { g_stop = 1; });
        return saveFrames(v, view_out, view_frames, timeouts.reply_s);
      }
      if (as_json) {
        std::cout << v.dump() << "\n";
      } else {
        std::cout << "page   : " << v.value("url", "") << "\nstream : " << v.value("stream", "")
                  << "   (ffplay -f mpjpeg URL, or a browser)\nframe  : " << v.value("frame", "") << "\n";
        for (const char* k : {"viewers", "clients", "frames_published", "frames_drawn", "frames_sent", "frames_dropped",
                              "slow_closed", "rejected", "bad_requests", "draw_ms_last", "draw_ms_max"}) {
          if (v.contains(k)) std::cout << k << " : " << v[k].dump() << "\n";
        }
      }
    } else if (cmd == "teach") {
      const json reply = call({{"cmd", "teach"}, {"dir", absolute(dir)}});
      std::cout << reply.value("message", "teach mode") << "\n";
    } else if (cmd == "repeat") {
      // The daemon plans the route and refuses an unknown one before anything moves; the
      // repeat itself is this operator command, as without a route.
      json request = {{"cmd", "repeat"}, {"map", absolute(map)}};
      if (!route.empty()) request["route"] = route;
      if (to >= 0) request["to"] = to;
      if (from >= 0) request["from"] = from;
      const json reply = call(request);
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
