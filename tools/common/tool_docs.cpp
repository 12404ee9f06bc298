// SPDX-License-Identifier: MIT
#include "linenav/tools/common/tool_docs.hpp"

namespace linenav::tools {

ToolDoc linenavDoc() {
  ToolDoc doc;
  doc.name = "linenav";
  doc.summary = "maps, recordings, device bring-up and simulation for linenav navigation";
  doc.description =
      "linenav is the offline and bring-up tool of the linenav teach-and-repeat navigation stack (a robot "
      "follows a path it was shown once, from 2D line segments in its camera images). It builds maps of key "
      "images from teach recordings (map build) and shows them (map show), imports outside image sequences "
      "(record import), localizes recordings in maps (localize), brings up cameras and robots by the addresses "
      "the daemon's configuration uses (camera, robot), runs the simulated world and devices (sim), the "
      "teach-map-repeat demo (demo) and the deadline profile of the real-time pipeline (profile).\n"
      "\n"
      "Cameras are named aravis:ID-OR-IP, v4l2:/dev/videoN, replay:RECORDING-DIR or sim:WORLD; robots "
      "/dev/ttyS0, /dev/ttyUSB0, tcp:HOST:PORT or sim:.\n"
      "\n"
      "Every command that reports figures takes --json and then prints one JSON object on stdout instead of "
      "text (the servers sim robot and camera fake-gige print one JSON line when ready and one when they stop). "
      "Progress goes to stderr: a bar on a terminal, plain lines otherwise; LINENAV_PROGRESS=bar, lines or off "
      "overrides the choice.";
  doc.exit_status = standardExitStatus(true);
  doc.files =
      "conf/worlds/NAME.yaml\tthe simulated worlds: looked up under the working directory, the source tree and "
      "LINENAV_WORLDS\n";
  doc.see_also = "linenavd(8), linenavctl(1)";
  return doc;
}

ToolDoc linenavdDoc() {
  ToolDoc doc;
  doc.name = "linenavd";
  doc.man_section = 8;
  doc.summary = "line-segment visual navigation daemon for a Pioneer 3DX";
  doc.description =
      "linenavd runs the real-time teach-and-repeat pipeline: acquisition, line extraction, three-view matching "
      "and control as pinned threads joined by lock-free rings, the ARCOS driver of the robot and a watchdog "
      "that enforces the deadline and latches an emergency stop. It loads and validates its configuration "
      "first (a bad key stops it with a message naming file, line and key), opens the camera and the robot "
      "named there, and serves status and commands on a Unix socket (see linenavctl(1)).\n"
      "\n"
      "Under systemd it runs as linenavd.service (Type=notify): READY=1 once serving, WATCHDOG=1 only while "
      "its own watchdog judges the pipeline healthy.";
  doc.exit_status =
      "0\tstopped on request (SIGTERM, SIGINT), or --check found the configuration valid\n"
      "1\tcould not start (a device could not be opened) or failed while running\n"
      "2\tunknown option, bad value, or invalid configuration: nothing was done\n";
  doc.files =
      "/etc/linenav/linenavd.yaml\tthe configuration; every key documented in it\n"
      "/run/linenav/linenavd.sock\tthe control socket (status.socket)\n"
      "/var/lib/linenav/estop.json\ta latched emergency stop, kept across restarts until released "
      "(state.dir)\n";
  doc.see_also = "linenavctl(1), linenav(1), systemd.service(5)";
  return doc;
}

ToolDoc linenavctlDoc() {
  ToolDoc doc;
  doc.name = "linenavctl";
  doc.summary = "status and control client of linenavd";
  doc.description =
      "linenavctl talks to a running linenavd(8) over its Unix socket: it prints the daemon's status (mode, "
      "key images, match counts, commands, latencies, deadline misses, e-stop state and reason, robot state), "
      "latches and releases the emergency stop, and switches between idle, teach and repeat.";
  doc.exit_status =
      "0\tdone\n"
      "1\tthe daemon refused the request, or could not be reached\n"
      "2\tunknown command or option, or bad value: nothing was done\n";
  doc.files = "/run/linenav/linenavd.sock\tthe daemon's control socket (--socket)\n";
  doc.see_also = "linenavd(8), linenav(1)";
  return doc;
}

}  // namespace linenav::tools
