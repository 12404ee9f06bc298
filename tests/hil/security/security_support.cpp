// SPDX-License-Identifier: MIT
// The security benches' shared helpers; see security_support.hpp.
#include "security_support.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdio>

namespace linenav::security {

using namespace std::chrono_literals;

EstopTiming timedEstop(const DaemonProcess& d) {
  EstopTiming t;
  const double start = monotonicSeconds();
  const ProcessRun r = d.ctl({"--timing", "estop"});
  t.code = r.code;
  t.wall_ms = r.wall_ms;
  if (const auto p = r.err.find("total "); p != std::string::npos) t.request_ms = std::stod(r.err.substr(p + 6));
  const bool seen = waitFor(
      [&] {
        const double at = d.status().at("sim").at("last_estop_s").get<double>();
        if (at < start) return false;
        t.robot_ms = (at - start) * 1000.0;
        return true;
      },
      2.0, 5);
  if (!seen) {
    const json s = d.status();
    t.note = "linenavctl: " + r.err + "; robot " + s.at("robot").dump() + "; sim " + s.at("sim").dump();
  }
  return t;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? -1.0 : v[v.size() / 2];
}

void expectFastEstops(const std::vector<EstopTiming>& runs, const std::vector<EstopTiming>& quiet) {
  std::vector<double> request;
  std::vector<double> quiet_request;
  for (const EstopTiming& t : quiet) quiet_request.push_back(t.request_ms);
  const double quiet_max = *std::max_element(quiet_request.begin(), quiet_request.end());
  for (const EstopTiming& t : runs) {
    EXPECT_EQ(t.code, 0);
    EXPECT_GE(t.robot_ms, 0.0) << "no E_STOP reached the robot within 2 s: " << t.note;
    EXPECT_LE(t.request_ms, quiet_max + kEstopEachMs);
    request.push_back(t.request_ms);
  }
  EXPECT_LE(median(request), median(quiet_request) + kEstopTargetMs);
}

void report(const char* what, const std::vector<EstopTiming>& runs) {
  std::vector<double> request;
  std::vector<double> wall;
  std::vector<double> robot;
  for (const EstopTiming& t : runs) {
    request.push_back(t.request_ms);
    wall.push_back(t.wall_ms);
    robot.push_back(t.robot_ms);
  }
  std::printf(
      "[security] %s: %zu x linenavctl estop: request median %.1f max %.1f ms | process median %.1f max %.1f ms"
      " | to E_STOP at the robot median %.1f max %.1f ms\n",
      what, runs.size(), median(request), *std::max_element(request.begin(), request.end()), median(wall),
      *std::max_element(wall.begin(), wall.end()), median(robot), *std::max_element(robot.begin(), robot.end()));
  ::testing::Test::RecordProperty("estop_request_max_ms",
                                  std::to_string(*std::max_element(request.begin(), request.end())));
}

std::vector<EstopTiming> quietEstops(const DaemonProcess& d) {
  std::vector<EstopTiming> runs;
  for (int i = 0; i < 5; ++i) runs.push_back(timedEstop(d));
  report("quiet (no hostile client)", runs);
  const ProcessRun r = d.ctl({"release"});
  EXPECT_EQ(r.code, 0) << r.err;
  return runs;
}

void raiseFileLimit() {
  rlimit l{};
  ::getrlimit(RLIMIT_NOFILE, &l);
  l.rlim_cur = l.rlim_max;
  ::setrlimit(RLIMIT_NOFILE, &l);
}

std::unique_ptr<DaemonProcess> drivingDaemon(const std::string& name, const DaemonOptions& o) {
  DaemonOptions opts = o;
  opts.map_root = fs::path(kMap).parent_path().string();
  opts.realtime = true;
  auto d = std::make_unique<DaemonProcess>(name, opts);
  const ProcessRun r = d->ctl({"repeat", kMap});
  EXPECT_EQ(r.code, 0) << r.err;
  const bool moving = waitFor([&] { return d->status().at("sim").at("v").get<double>() > 0.1; }, 30.0);
  EXPECT_TRUE(moving) << "the robot never drove: " << d->status().dump() << "\n" << d->log();
  return d;
}

}  // namespace linenav::security
