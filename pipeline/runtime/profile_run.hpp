// SPDX-License-Identifier: MIT
// `linenav profile`: runs the full threaded repeat pipeline (RepeatPipeline: pinned stages
// on rings, the watchdog) against the simulated bench for a given time and reports its
// timing (profile.hpp).
//
// World mode: a scripted teach run of the world (sim_loop::teach, like `linenav sim
// record`) builds the map with map::MapBuilder (or --map loads one), then the repeat runs
// with the simulated camera at `fps` rendering from the simulated Pioneer's ground truth and
// the real ArcosRobot driver talking ARCOS to it over a pty (sim::SimBench).
// Recording mode: the map is built from the recording, which is then replayed (looping) at
// its recorded rate into the same pipeline, driving the simulated Pioneer.
//
// End-to-end ends where the command is written on the wire: a tap on the driver's transport
// logs when each VEL/RVEL write returned, and each command the control stage issued is
// paired with the first write carrying its values (see profile_run.cpp).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/pipeline/runtime/profile.hpp"
#include "linenav/pipeline/runtime/status.hpp"

namespace linenav::pipeline {

struct ProfileSpec {
  std::string world = "corridor";  // name or file; ignored when recording is set
  std::string recording;           // replay this recording instead of the simulated camera
  std::string map;                 // load this map instead of teaching one
  std::string save_map;            // save the taught map here
  double seconds = 60.0;
  double fps = 30.0;  // simulated camera rate (world mode)
  double teach_fps = 6.0;
  std::optional<double> lambda;  // IBVS gain; default sim_loop::repeatNavigatorOptions()
  std::optional<int> stress;     // busy threads at normal priority; 0 = one per core
  bool release_latches = true;   // release a latched stop and go on, counting it
  // Attach the live view (config.view's rate, quality; on a free loopback port) with one
  // viewer reading its MJPEG stream for the whole repeat: the profile with a viewer.
  bool view = false;
  core::DaemonConfig config = defaultProfileConfig();
  std::function<void(const std::string&)> progress;  // one-line progress messages
  // Called about every 100 ms while the repeat runs (seconds elapsed of `seconds`, the
  // pipeline's status), in place of the progress message every 10 s; may be empty.
  std::function<void(double elapsed_s, const StatusSnapshot& status)> on_repeat;

  // The daemon's defaults with conf/linenavd.yaml's thread layout: acquire and extract on
  // CPU 0, match, control and the watchdog on CPU 1, SCHED_FIFO 50..80; memory not locked.
  [[nodiscard]] static core::DaemonConfig defaultProfileConfig();
};

// Throws std::runtime_error (or the loaders' errors) naming what is wrong with the spec.
[[nodiscard]] ProfileReport runProfile(const ProfileSpec& spec);

// Busy threads at normal priority, unpinned, until destroyed (--stress).
class CpuStress {
 public:
  explicit CpuStress(int threads);
  ~CpuStress();
  CpuStress(const CpuStress&) = delete;
  CpuStress& operator=(const CpuStress&) = delete;
  [[nodiscard]] int threads() const noexcept { return static_cast<int>(threads_.size()); }

 private:
  std::vector<std::jthread> threads_;
};

}  // namespace linenav::pipeline
