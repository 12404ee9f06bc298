// SPDX-License-Identifier: MIT
// `linenav profile`: the deadline profile of the threaded repeat pipeline on the simulated
// bench (pipeline/runtime/profile_run.hpp): per-stage and end-to-end latency percentiles,
// period jitter, deadline misses, drops; as text, JSON (--json) and a PNG histogram (--png).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "command.hpp"
#include "linenav/core/config.hpp"
#include "linenav/pipeline/runtime/profile_run.hpp"

namespace linenav::tools {

namespace {

struct ProfileArgs {
  pipeline::ProfileSpec spec;
  std::string config;
  std::string png;
  bool json = false;
  double lambda = 0.0;
  int stress = -1;  // -1: off; 0: one thread per core
  bool no_release = false;
};

int runProfileCommand(ProfileArgs& a) {
  pipeline::ProfileSpec spec = a.spec;
  if (!a.config.empty()) spec.config = core::loadConfig(a.config);
  if (a.lambda > 0.0) spec.lambda = a.lambda;
  if (a.stress >= 0) spec.stress = a.stress;
  spec.release_latches = !a.no_release;
  // Messages (teaching, map built, latches) as lines; the timed repeat as a bar or lines.
  Progress progress("linenav profile", 0, "s");
  spec.progress = [&progress](const std::string& m) { progress.note(m); };
  bool repeating = false;
  spec.on_repeat = [&](double elapsed_s, const pipeline::StatusSnapshot& s) {
    if (!repeating) progress.restart("linenav profile", spec.seconds, "s");
    repeating = true;
    progress.update(elapsed_s, std::string(s.nav_state ? toString(*s.nav_state) : "-") + ", " +
                                   std::to_string(s.frames) + " frames, " + std::to_string(s.deadline_misses) +
                                   " deadline misses");
  };
  const pipeline::ProfileReport r = pipeline::runProfile(spec);
  progress.finish();
  if (!a.png.empty()) pipeline::writeHistogramPng(r, a.png);
  if (a.json) {
    nlohmann::json j = pipeline::toJson(r);
    if (!a.png.empty()) j["png"] = a.png;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%s", pipeline::toText(r).c_str());
    if (!a.png.empty()) std::printf("  histogram: %s\n", a.png.c_str());
  }
  return 0;
}

}  // namespace

void register_profile(CLI::App& app) {
  auto* cmd = app.add_subcommand("profile", "Deadline profile of the threaded repeat pipeline on the simulated bench");
  static ProfileArgs a;
  cmd->add_option("--world", a.spec.world, "simulated world name or file (corridor, room)")->capture_default_str();
  cmd->add_option("--recording", a.spec.recording, "replay this recording at its rate instead of the simulated camera");
  cmd->add_option("--map", a.spec.map, "use this map instead of teaching one");
  cmd->add_option("--save-map", a.spec.save_map, "save the taught map to this directory");
  cmd->add_option("--seconds", a.spec.seconds, "how long the repeat pipeline runs")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--fps", a.spec.fps, "simulated camera rate")->capture_default_str()->check(CLI::Range(1.0, 120.0));
  cmd->add_option("--teach-fps", a.spec.teach_fps, "teach camera rate")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 60.0));
  cmd->add_option("--lambda", a.lambda, "IBVS gain of eq. (14) (default: the simulated repeats' 1.5)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--config", a.config,
                  "daemon config giving the pipeline's threads, priorities and deadline (default: conf/linenavd.yaml's "
                  "layout)");
  cmd->add_option("--stress", a.stress,
                  "load the CPUs with N busy threads at normal priority (0 or no N: one per core)")
      ->expected(0, 1)
      ->default_str("0")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-release", a.no_release,
                "end the profile at the first latched emergency stop instead of releasing it");
  cmd->add_flag("--view", a.spec.view,
                "attach the live view and one viewer reading its MJPEG stream (the profile with a viewer)");
  cmd->add_flag("--json", a.json, "print the report as one JSON object");
  cmd->add_option("--png", a.png, "write the latency histograms to this PNG");
  cmd->callback([] {
    try {
      const int rc = runProfileCommand(a);
      if (rc != 0) exitWith(rc);
    } catch (const CLI::RuntimeError&) {
      throw;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "linenav profile: %s\n", e.what());
      exitWith(1);
    }
  });
}

}  // namespace linenav::tools
