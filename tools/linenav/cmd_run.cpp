// SPDX-License-Identifier: MIT
// `linenav run show RUN --out run.png`: what a repeat did, from the run directory linenavd
// left in state.dir/runs (pipeline/runtime/run_log.hpp): omega, v, the match counts and
// the key image against time with the key switches, the navigator's state and what became
// of each command, the latches, and the path when the run has odometry or ground truth.
// `linenav run list [STATE_DIR]`: the runs kept, oldest first.
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "command.hpp"
#include "linenav/pipeline/runtime/run_log.hpp"
#include "plot.hpp"

namespace linenav::tools {

namespace {

namespace fs = std::filesystem;
using pipeline::RunData;

const cv::Scalar kBlue(200, 90, 20);
const cv::Scalar kRed(40, 40, 210);
const cv::Scalar kGreen(60, 160, 40);
const cv::Scalar kGrey(150, 150, 150);
const cv::Scalar kOrange(0, 140, 255);

cv::Scalar stateColour(const std::string& s) {
  if (s == "navigating") return {120, 200, 120};
  if (s == "lost") return {60, 160, 255};
  if (s == "end_of_map") return {220, 160, 80};
  return {190, 190, 190};  // initializing
}

// RUN is a run directory, or "latest": the newest run under STATE_DIR/runs.
fs::path resolveRun(const std::string& run, const std::string& state_dir) {
  if (run != "latest") return run;
  const std::vector<fs::path> runs = pipeline::listRuns(fs::path(state_dir) / "runs");
  if (runs.empty()) throw pipeline::RunLogError((fs::path(state_dir) / "runs").string() + ": no runs");
  return runs.back();
}

// The odometry sample nearest in time to t (samples in time order).
cv::Point2d odometryAt(const std::vector<double>& ts, const std::vector<double>& xs, const std::vector<double>& ys,
                       double t) {
  if (ts.empty()) return {NAN, NAN};
  const auto it = std::lower_bound(ts.begin(), ts.end(), t);
  std::size_t i = static_cast<std::size_t>(it - ts.begin());
  if (i == ts.size() || (i > 0 && t - ts[i - 1] < ts[i] - t)) i = i == 0 ? 0 : i - 1;
  return {xs[i], ys[i]};
}

int showRun(const fs::path& dir, const std::string& out, bool json) {
  const RunData r = pipeline::readRun(dir);
  const pipeline::CsvTable& tr = r.trace;
  const std::vector<double> t = tr.numbers("t_s");
  const std::vector<double> omega = tr.numbers("omega");
  const std::vector<double> v = tr.numbers("v");
  const std::vector<double> I_N = tr.numbers("I_N");
  const std::vector<std::string> state = tr.text("state");
  const std::vector<std::string> verdict = tr.text("verdict");
  const std::vector<double> switched = tr.has("switched") ? tr.numbers("switched") : std::vector<double>(t.size(), 0);
  std::vector<double> odo_t, odo_x, odo_y, odo_v;
  if (!r.odometry.header.empty()) {
    odo_t = r.odometry.numbers("t_s");
    odo_x = r.odometry.numbers("x");
    odo_y = r.odometry.numbers("y");
    odo_v = r.odometry.numbers("v");
  }
  std::vector<cv::Point2d> truth;
  const std::vector<double> truth_x = tr.has("truth_x") ? tr.numbers("truth_x") : std::vector<double>(t.size(), NAN);
  const std::vector<double> truth_y = tr.has("truth_y") ? tr.numbers("truth_y") : std::vector<double>(t.size(), NAN);
  for (std::size_t i = 0; i < truth_x.size(); ++i) {
    if (!std::isnan(truth_x[i])) truth.emplace_back(truth_x[i], truth_y[i]);
  }
  std::vector<cv::Point2d> odometry;
  for (std::size_t i = 0; i < odo_t.size(); ++i) odometry.emplace_back(odo_x[i], odo_y[i]);

  double t0 = t.empty() ? 0.0 : t.front();
  double t1 = t.empty() ? 1.0 : t.back();
  if (!odo_t.empty()) {
    t0 = std::min(t0, odo_t.front());
    t1 = std::max(t1, odo_t.back());
  }

  // Key switches, state bands, verdict bands, counts.
  std::vector<plot::Mark> switch_marks;
  std::vector<plot::Point> switch_points;
  std::vector<plot::Band> state_bands;
  std::vector<plot::Band> verdict_bands;
  std::map<std::string, int> states;
  std::map<std::string, int> verdicts;
  int switches = 0;
  const double frame_dt = t.size() > 1 ? (t.back() - t.front()) / static_cast<double>(t.size() - 1) : 0.1;
  for (std::size_t i = 0; i < t.size(); ++i) {
    ++states[state[i]];
    ++verdicts[verdict[i]];
    const double next = i + 1 < t.size() ? t[i + 1] : t[i] + frame_dt;
    if (state_bands.empty() || state[i] != state[i - 1]) {
      state_bands.push_back({t[i], next, stateColour(state[i])});
    } else {
      state_bands.back().x1 = next;
    }
    if (verdict[i] != "sent") {
      verdict_bands.push_back({t[i], next, verdict[i] == "latched" ? kRed : verdict[i] == "late" ? kOrange : kGrey});
    }
    if (switched[i] > 0.5) {
      ++switches;
      switch_marks.push_back({t[i], cv::Scalar(120, 200, 255)});
      cv::Point2d at{truth_x[i], truth_y[i]};
      if (std::isnan(at.x)) at = odometryAt(odo_t, odo_x, odo_y, t[i]);
      if (!std::isnan(at.x)) switch_points.push_back({at, "#" + std::to_string(static_cast<int>(I_N[i])), kOrange});
    }
  }
  std::vector<plot::Mark> latch_marks;
  for (const auto& l : r.latches) latch_marks.push_back({l.value("t_s", 0.0), kRed});
  auto with = [](std::vector<plot::Mark> a, const std::vector<plot::Mark>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };

  std::vector<plot::TimePanel> panels;
  {
    plot::TimePanel p;
    p.title = "omega (rad/s)";
    if (tr.has("omega_law")) p.series.push_back({t, tr.numbers("omega_law"), kGrey, "law", false, 1});
    p.series.push_back({t, omega, kBlue, "command", false, 1});
    p.marks = latch_marks;
    panels.push_back(p);
  }
  {
    plot::TimePanel p;
    p.title = "v (m/s); strip: command late (orange), refused latched (red), not sent (grey)";
    p.series.push_back({t, v, kBlue, "command", true, 1});
    if (!odo_v.empty()) p.series.push_back({odo_t, odo_v, kGreen, "odometry", false, 1});
    p.marks = latch_marks;
    p.bands = verdict_bands;
    panels.push_back(p);
  }
  {
    plot::TimePanel p;
    p.title = "matches";
    if (tr.has("n_P_a")) p.series.push_back({t, tr.numbers("n_P_a"), kGrey, "n(I_P, I_a)", false, 1});
    p.series.push_back({t, tr.numbers("n_a_N"), kBlue, "n(I_a, I_N)", false, 1});
    p.series.push_back({t, tr.numbers("n_a_N_NN"), kRed, "n(I_a, I_N, I_NN)", false, 1});
    p.marks = latch_marks;
    panels.push_back(p);
  }
  {
    plot::TimePanel p;
    p.title = "key image I_N, switches; strip: state (grey init, green navigating, orange lost, blue end)";
    p.series.push_back({t, I_N, kBlue, "I_N", true, 2});
    p.marks = with(switch_marks, latch_marks);
    p.bands = state_bands;
    p.zero_line = false;
    panels.push_back(p);
  }

  const bool has_path = !truth.empty() || !odometry.empty();
  const int plots_w = 1100;
  const int path_w = has_path ? 520 : 0;
  const int header_h = 46;
  cv::Mat img(900 + header_h, plots_w + path_w, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::string title = r.meta.value("run", dir.filename().string()) + "   map " +
                            r.meta.value("/map/dir"_json_pointer, std::string("?")) + " (" +
                            r.meta.value("/map/id"_json_pointer, std::string("?")) + ")";
  const bool complete = r.meta.value("complete", false);
  const std::string end =
      complete ? "ended: " + r.meta.value("end", std::string()) : "incomplete: the daemon stopped before the run ended";
  cv::putText(img, title, {10, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  char line2[256];
  std::snprintf(line2, sizeof line2, "%s   %zu frames, %d key switches, %zu latch(es); %s",
                r.meta.value("started", std::string()).c_str(), t.size(), switches, r.latches.size(), end.c_str());
  cv::putText(img, line2, {10, 38}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  plot::drawTimePanels(img, cv::Rect(0, header_h, plots_w, 900 - 6), t0, t1, panels);
  std::string path_source;
  double path_m = 0.0;
  if (has_path) {
    std::vector<plot::Path> paths;
    if (!truth.empty()) {
      paths.push_back({truth, kGreen, "ground truth", 2});
      path_source = "ground_truth";
      path_m = plot::pathLength(truth);
    }
    if (!odometry.empty()) {
      paths.push_back({odometry, kBlue, "odometry", 1});
      if (path_source.empty()) {
        path_source = "odometry";
        path_m = plot::pathLength(odometry);
      }
    }
    plot::drawTopView(img, cv::Rect(plots_w, header_h, path_w, 900 - 6), "path (key switches numbered)", paths,
                      switch_points);
  }
  if (!cv::imwrite(out, img)) {
    std::fprintf(stderr, "linenav run show: %s: cannot write\n", out.c_str());
    return 1;
  }
  if (json) {
    printJson(
        {{"run", dir.string()},
         {"out", out},
         {"complete", complete},
         {"end", r.meta.value("end", std::string())},
         {"map", r.meta.value("map", nlohmann::json::object())},
         {"frames", t.size()},
         {"duration_s", t.empty() ? 0.0 : t.back() - t.front()},
         {"key_switches", switches},
         {"states", states},
         {"verdicts", verdicts},
         {"latches", r.latches.size()},
         {"odometry_samples", odometry.size()},
         {"trace_truncated", tr.truncated_last_row},
         {"path", has_path ? nlohmann::json{{"source", path_source}, {"length_m", path_m}} : nlohmann::json(nullptr)}});
    return 0;
  }
  std::printf("%s: %zu frames over %.1f s, %d key switches, %zu latch(es); %s\n", dir.string().c_str(), t.size(),
              t.empty() ? 0.0 : t.back() - t.front(), switches, r.latches.size(), end.c_str());
  std::printf("  commands:");
  for (const auto& [k, n] : verdicts) std::printf(" %s %d", k.c_str(), n);
  std::printf("\n  states:");
  for (const auto& [k, n] : states) std::printf(" %s %d", k.c_str(), n);
  std::printf("\n");
  if (has_path) std::printf("  path: %.1f m from %s\n", path_m, path_source.c_str());
  if (tr.truncated_last_row) std::printf("  (the last trace row was cut by a crash and left out)\n");
  std::printf("  plot written to %s\n", out.c_str());
  return 0;
}

int listRunsCommand(const std::string& state_dir, bool json) {
  nlohmann::json list = nlohmann::json::array();
  for (const fs::path& dir : pipeline::listRuns(fs::path(state_dir) / "runs")) {
    nlohmann::json e{{"run", dir.string()}};
    try {
      const RunData r = pipeline::readRun(dir);
      e["started"] = r.meta.value("started", std::string());
      e["complete"] = r.meta.value("complete", false);
      e["end"] = r.meta.value("end", std::string());
      e["map"] = r.meta.value("/map/dir"_json_pointer, std::string());
      e["frames"] = r.trace.rows.size();
      e["latches"] = r.latches.size();
    } catch (const std::exception& ex) {
      e["error"] = ex.what();
    }
    list.push_back(e);
  }
  if (json) {
    printJson({{"state_dir", state_dir}, {"runs", list}});
    return 0;
  }
  if (list.empty()) std::printf("no runs in %s\n", (fs::path(state_dir) / "runs").c_str());
  for (const auto& e : list) {
    if (e.contains("error")) {
      std::printf("%s  unreadable: %s\n", e["run"].get<std::string>().c_str(), e["error"].get<std::string>().c_str());
      continue;
    }
    std::printf("%s  %6zu frames  %s  %s%s\n", e["run"].get<std::string>().c_str(), e["frames"].get<std::size_t>(),
                e["map"].get<std::string>().c_str(),
                e["complete"].get<bool>() ? e["end"].get<std::string>().c_str() : "incomplete",
                e["latches"].get<std::size_t>() > 0 ? "  (latched)" : "");
  }
  return 0;
}

}  // namespace

void register_run(CLI::App& app) {
  CLI::App& group = commandGroup(app, "run", "Look at what linenavd's repeats left in state.dir/runs");

  auto* show = group.add_subcommand("show", "Plot a run: omega, v, matches, key switches, state, path");
  static std::string run;
  static std::string out = "run.png";
  static std::string state_dir = "/var/lib/linenav";
  static bool show_json = false;
  show->add_option("RUN", run, "run directory, or 'latest' (the newest under --state-dir)")->required();
  show->add_option("--out", out, "PNG to write")->capture_default_str();
  show->add_option("--state-dir", state_dir, "the daemon's state.dir, for RUN = latest")->capture_default_str();
  addJsonFlag(show, show_json);
  show->callback([] {
    try {
      const int rc = showRun(resolveRun(run, state_dir), out, show_json);
      if (rc != 0) exitWith(rc);
    } catch (const pipeline::RunLogError& e) {
      std::fprintf(stderr, "linenav run show: %s\n", e.what());
      exitWith(1);
    }
  });

  auto* list = group.add_subcommand("list", "The runs kept, oldest first");
  static std::string list_dir = "/var/lib/linenav";
  static bool list_json = false;
  list->add_option("STATE_DIR", list_dir, "the daemon's state.dir")->capture_default_str();
  addJsonFlag(list, list_json);
  list->callback([] {
    const int rc = listRunsCommand(list_dir, list_json);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
