// SPDX-License-Identifier: MIT
// `linenav map build RECORDING MAP [--from BASE]`: key image selection (Sec. II-C) over a teach
// recording, saved as a map directory; with --from, the recording's first frame is localized
// in map BASE (a branch taught from a place BASE knows) and the map remembers where.
// `linenav map show MAP --out sheet.png`: a contact sheet of the key images with their lines
// drawn, the map's graph, and the taught path seen from above: the teach recording's ground
// truth (simulated or imported poses) or else its odometry, with the key images placed on
// it; the key images' own poses when no recording is found. The graph is drawn with one
// colour per taught route (a merged map, `linenav map merge`), joins thicker, and printed as
// text.
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "command.hpp"
#include "linenav/core/config.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/pipeline/features/undistort.hpp"
#include "linenav/pipeline/map/graph.hpp"
#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "plot.hpp"

namespace linenav::tools {

namespace {

namespace fs = std::filesystem;

std::string keyImagesText(std::size_t n) {
  return std::to_string(n) + (n == 1 ? " key image" : " key images");
}

nlohmann::json keyImagesJson(const map::Map& m) {
  nlohmann::json keys = nlohmann::json::array();
  for (const map::KeyImage& k : m.keyImages()) {
    keys.push_back({{"id", k.id},
                    {"frame", k.frame},
                    {"time_s", k.time_s},
                    {"segments", k.features.size()},
                    {"pose", k.pose ? toJson(*k.pose) : nlohmann::json(nullptr)}});
  }
  return keys;
}

// A route taught from a place of map `base`: initial localization (Sec. II-D) of its first
// frame (the map's first key image) in `base`, remembered in the map so that `linenav map
// merge` joins it there. Throws when that place is not in `base`.
map::RouteStart localizeStart(const map::Map& m, const std::string& base_dir) {
  map::LoadOptions lo;
  lo.camera = m.intrinsics();
  lo.images = false;
  const map::Map base = map::loadMap(base_dir, lo);
  map::Localizer localizer(base);
  const map::InitialResult r = localizer.initial(m.key(0).features);
  if (!r.ok) {
    throw std::runtime_error("--from " + base_dir +
                             ": the recording's first frame is not localized in that map (best key image " +
                             std::to_string(r.best) + " with " + std::to_string(r.best_matches) +
                             " matches): teach a branch from a place the map knows");
  }
  return {fs::absolute(base_dir).lexically_normal().string(), r.best, r.best_matches};
}

int buildMap(const std::string& recording, const std::string& out, const std::string& config_path, bool no_images,
             bool json, const std::string& from) {
  core::DaemonConfig config;
  if (!config_path.empty()) config = core::loadConfig(config_path);
  const camera::RecordingReader rec(recording);
  const core::Intrinsics K = rec.meta().intrinsics;
  map::MapBuilderOptions options = map::MapBuilderOptions::fromConfig(config);
  options.keep_images = !no_images;
  options.source = fs::absolute(recording).string();
  map::MapBuilder builder(K, options);
  const int total = static_cast<int>(rec.size());
  cv::Mat gray(K.height, K.width, CV_8UC1);
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t first_ns = rec.rows().empty() ? 0 : rec.rows().front().capture_ns;
  Progress progress("map build", total, "frames");
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const camera::RecordingRow& row = rec.rows()[i];
    rec.frame(i, gray);
    // Ground truth when the recording has it (simulated), else odometry: either only
    // places the key images for people and plots; navigation never uses it.
    (void)builder.addFrame(gray, 1e-9 * static_cast<double>(row.capture_ns - first_ns),
                           row.ground_truth ? *row.ground_truth : row.odometry);
    progress.update(builder.frames(), keyImagesText(builder.keyImages()));
  }
  const int frames = builder.frames();
  const map::Map m = builder.finish();
  progress.finish(keyImagesText(m.size()));
  if (m.size() < 2) {
    std::fprintf(stderr, "linenav map build: %s: %d frames gave %zu key image(s); a map needs two\n", recording.c_str(),
                 frames, m.size());
    return 1;
  }
  map::Map built = m;
  if (!from.empty()) {
    built.setStart(localizeStart(m, from));
    std::fprintf(json ? stderr : stdout,
                 "the route starts at key image %d of %s (%d two-view matches); `linenav map merge %s %s --out MAP` "
                 "joins it there\n",
                 built.start()->key_image, from.c_str(), built.start()->matches, from.c_str(), out.c_str());
  }
  map::saveMap(built, out);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (json) {
    printJson({{"recording", recording},
               {"map", out},
               {"frames", frames},
               {"key_images", m.size()},
               {"edges", m.edges().size()},
               {"seconds", secs},
               {"keys", keyImagesJson(m)}});
    return 0;
  }
  std::printf("%d frames -> %zu key images (%.1f s), saved to %s\n", frames, m.size(), secs, out.c_str());
  std::printf("  id  frame   time_s  segments  pose (x, y, theta)\n");
  for (const map::KeyImage& k : m.keyImages()) {
    std::printf("  %3d %6d %8.2f %9zu", k.id, k.frame, k.time_s, k.features.size());
    if (k.pose) std::printf("  (%.2f, %.2f, %.1f deg)", k.pose->x, k.pose->y, k.pose->theta * 180.0 / M_PI);
    std::printf("\n");
  }
  return 0;
}

// The taught path of a map: from its recording (the one given, else the map's source when
// it is still there), ground truth when every row has it, else odometry; without a
// recording, the key images' poses in order.
struct TaughtPath {
  std::vector<cv::Point2d> xy;
  std::string source;  // ground_truth | odometry | key_images | "" (nothing to draw)
  std::string recording;
};

TaughtPath taughtPath(const map::Map& m, const std::string& recording) {
  TaughtPath p;
  const std::string rec = recording.empty() ? m.params().source : recording;
  std::error_code ec;
  if (!rec.empty() && (!recording.empty() || fs::exists(fs::path(rec) / "recording.yaml", ec))) {
    try {
      const camera::RecordingReader r(rec);
      const bool truth = !r.rows().empty() && std::all_of(r.rows().begin(), r.rows().end(),
                                                          [](const auto& row) { return row.ground_truth.has_value(); });
      for (const camera::RecordingRow& row : r.rows()) {
        const core::Pose2 q = truth ? *row.ground_truth : row.odometry;
        p.xy.emplace_back(q.x, q.y);
      }
      p.source = truth ? "ground_truth" : "odometry";
      p.recording = rec;
      return p;
    } catch (const std::exception& e) {
      if (!recording.empty()) throw;  // asked for: say why it cannot be read
      std::fprintf(stderr,
                   "linenav map show: the map's recording %s cannot be read (%s); drawing the key images' poses\n",
                   rec.c_str(), e.what());
    }
  }
  for (const map::KeyImage& k : m.keyImages()) {
    if (k.pose) p.xy.emplace_back(k.pose->x, k.pose->y);
  }
  if (!p.xy.empty()) p.source = "key_images";
  return p;
}

// Each route: its name, key images in order, and the joins with their figures.
nlohmann::json routesJson(const map::Map& m) {
  nlohmann::json out = nlohmann::json::array();
  for (const std::string& name : map::routeNames(m)) {
    const std::vector<int> chain = map::routeChain(m, name);
    double length = 0.0;
    bool metres = true;
    for (std::size_t i = 1; i < chain.size(); ++i) {
      const std::optional<double> l = map::edgeLength(m, *map::findEdge(m, chain[i - 1], chain[i]));
      metres = metres && l.has_value();
      length += l.value_or(0.0);
    }
    out.push_back({{"name", name},
                   {"key_images", chain},
                   {"length_m", metres ? nlohmann::json(length) : nlohmann::json(nullptr)}});
  }
  return out;
}

int showMap(const std::string& dir, const std::string& out, int columns, const std::string& recording, bool json) {
  const map::Map m = map::loadMap(dir);
  const TaughtPath path = taughtPath(m, recording);
  const int tw = 320;
  const int th = 240;
  const int cols = std::max(1, std::min(columns, static_cast<int>(m.size())));
  const int rows = static_cast<int>((m.size() + cols - 1) / cols);
  const int label_h = 22;
  const int graph_h = 40 + 50 * ((static_cast<int>(m.size()) + 19) / 20);
  const int path_h = path.source.empty() ? 0 : 560;
  cv::Mat sheet(rows * (th + label_h) + graph_h + path_h, std::max(cols * tw, path_h > 0 ? 640 : 0), CV_8UC3,
                cv::Scalar(255, 255, 255));
  const double sx = static_cast<double>(tw) / m.intrinsics().width;
  const double sy = static_cast<double>(th) / m.intrinsics().height;
  // Key images are stored as the camera saw them; with a distorted lens the lines are in
  // undistorted pixels, so the image is undistorted the way the extractor did it.
  std::optional<features::LensUndistortion> lens;
  if (m.intrinsics().hasDistortion()) lens.emplace(m.intrinsics());
  for (std::size_t i = 0; i < m.size(); ++i) {
    const map::KeyImage& k = m.keyImages()[i];
    const int x0 = static_cast<int>(i % cols) * tw;
    const int y0 = static_cast<int>(i / cols) * (th + label_h);
    cv::Mat tile = sheet(cv::Rect(x0, y0 + label_h, tw, th));
    if (!k.image.empty()) {
      cv::Mat small;
      cv::resize(lens ? lens->apply(k.image) : k.image, small, {tw, th}, 0, 0, cv::INTER_AREA);
      cv::cvtColor(small, tile, cv::COLOR_GRAY2BGR);
    } else {
      tile.setTo(cv::Scalar(40, 40, 40));
    }
    for (const features::Segment& s : k.features.segments) {
      // Colour by orientation: vertical-ish red, horizontal-ish green, others blue.
      const double c = std::abs(std::cos(s.theta));
      const cv::Scalar colour = c > 0.8 ? cv::Scalar(0, 0, 255) : (c < 0.3 ? cv::Scalar(0, 200, 0) : cv::Scalar(255, 80, 0));
      cv::line(tile, {static_cast<int>(s.a.x * sx), static_cast<int>(s.a.y * sy)},
               {static_cast<int>(s.b.x * sx), static_cast<int>(s.b.y * sy)}, colour, 1, cv::LINE_AA);
    }
    char label[96];
    std::snprintf(label, sizeof label, "#%d  frame %d  %zu lines", k.id, k.frame, k.features.size());
    cv::putText(sheet, label, {x0 + 4, y0 + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  // The graph: one node per key image, in rows of 20, an arrow per edge.
  const int gy = rows * (th + label_h) + 30;
  const int step = std::max(20, (cols * tw - 40) / 20);
  auto node = [&](int id) { return cv::Point(20 + (id % 20) * step, gy + 50 * (id / 20)); };
  cv::putText(sheet, "graph (" + std::to_string(m.size()) + " key images, " + std::to_string(m.edges().size()) + " edges)",
              {10, gy - 14}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // One colour per route (grey for a map of one route), named after the heading.
  const std::vector<std::string> routes = map::routeNames(m);
  static const cv::Scalar palette[] = {{120, 120, 120}, {0, 140, 255}, {200, 60, 160}, {40, 160, 40}, {220, 120, 0}};
  const auto colour = [&](const std::string& route) {
    const auto i = static_cast<std::size_t>(std::find(routes.begin(), routes.end(), route) - routes.begin());
    return palette[i % std::size(palette)];
  };
  int legend_x = 360;
  for (const std::string& r : routes) {
    cv::putText(sheet, "route " + r, {legend_x, gy - 14}, cv::FONT_HERSHEY_SIMPLEX, 0.5, colour(r), 1, cv::LINE_AA);
    legend_x += 30 + 10 * static_cast<int>(r.size()) + 50;
  }
  for (const map::Edge& e : m.edges()) {
    // The head's length is a fraction of the arrow's: keep it near 8 px, or an edge that
    // wraps to the next row gets a head of 150 px. A join between routes is drawn thicker.
    const double length = cv::norm(node(e.to) - node(e.from));
    cv::arrowedLine(sheet, node(e.from), node(e.to), colour(e.route), e.step || e.length_m ? 2 : 1, cv::LINE_AA, 0,
                    length > 0.0 ? std::min(0.3, 8.0 / length) : 0.15);
  }
  for (const map::KeyImage& k : m.keyImages()) {
    cv::circle(sheet, node(k.id), 7, cv::Scalar(0, 0, 200), cv::FILLED, cv::LINE_AA);
    cv::putText(sheet, std::to_string(k.id), node(k.id) + cv::Point(-6, 22), cv::FONT_HERSHEY_SIMPLEX, 0.35,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  if (path_h > 0) {
    std::vector<plot::Point> keys;
    for (const map::KeyImage& k : m.keyImages()) {
      if (k.pose) keys.push_back({{k.pose->x, k.pose->y}, "#" + std::to_string(k.id), cv::Scalar(0, 0, 200)});
    }
    const std::string label = path.source == "ground_truth" ? "taught path, ground truth of " + path.recording
                              : path.source == "odometry"   ? "taught path, odometry of " + path.recording
                                                            : "key image poses";
    plot::drawTopView(sheet, cv::Rect(0, sheet.rows - path_h, sheet.cols, path_h), "taught path (top view)",
                      {{path.xy, cv::Scalar(200, 90, 20), label, 2}}, keys);
  }
  if (!cv::imwrite(out, sheet)) {
    std::fprintf(stderr, "linenav map show: %s: cannot write\n", out.c_str());
    return 1;
  }
  if (json) {
    nlohmann::json edges = nlohmann::json::array();
    for (const map::Edge& e : m.edges()) edges.push_back({e.from, e.to});
    const map::MapParams& p = m.params();
    printJson({{"map", dir},
               {"key_images", m.size()},
               {"edges", m.edges().size()},
               {"sheet", out},
               {"intrinsics", toJson(m.intrinsics())},
               {"params",
                {{"min_three_view_matches", p.min_three_view_matches},
                 {"min_inlier_ratio", p.min_inlier_ratio},
                 {"min_length_px", p.min_length_px},
                 {"describe_smoothing_px", p.describe_smoothing_px},
                 {"source", p.source}}},
               {"keys", keyImagesJson(m)},
               {"graph", edges},
               {"routes", routesJson(m)},
               {"path", path.source.empty() ? nlohmann::json(nullptr)
                                            : nlohmann::json{{"source", path.source},
                                                             {"recording", path.recording},
                                                             {"poses", path.xy.size()},
                                                             {"length_m", plot::pathLength(path.xy)}}}});
    return 0;
  }
  std::printf("%zu key images, %zu edges; contact sheet written to %s\n", m.size(), m.edges().size(), out.c_str());
  std::printf("%s", map::describeGraph(m).c_str());
  if (!path.source.empty()) {
    const std::string from = path.source == "key_images" ? "key images' poses"
                             : path.source == "odometry" ? "odometry of " + path.recording
                                                         : "ground truth of " + path.recording;
    std::printf("taught path: %.1f m from the %s\n", plot::pathLength(path.xy), from.c_str());
  }
  return 0;
}

}  // namespace

void register_map(CLI::App& app) {
  CLI::App& group = commandGroup(app, "map", "Build and inspect maps of taught paths");

  auto* build = group.add_subcommand("build", "Select key images from a teach recording and save the map");
  static std::string recording;
  static std::string out;
  static std::string config;
  static bool no_images = false;
  static bool build_json = false;
  build->add_option("RECORDING", recording, "teach recording directory")->required();
  build->add_option("MAP", out, "map directory to write (replaced atomically)")->required();
  build->add_option("--config", config, "daemon config whose navigation section gives the key image criteria");
  build->add_flag("--no-images", no_images, "do not store the key image pixels");
  static std::string from;
  build->add_option("--from", from,
                    "the teach started at a place of this map: localize its first frame there and remember it for "
                    "`linenav map merge`");
  addJsonFlag(build, build_json);
  build->callback([] {
    const int rc = buildMap(recording, out, config, no_images, build_json, from);
    if (rc != 0) exitWith(rc);
  });

  auto* show = group.add_subcommand("show", "Draw the key images with their lines, and the graph");
  static std::string dir;
  static std::string sheet = "sheet.png";
  static int columns = 6;
  static std::string show_recording;
  static bool show_json = false;
  show->add_option("MAP", dir, "map directory")->required();
  show->add_option("--recording", show_recording,
                   "teach recording whose ground truth or odometry draws the taught path (default: the map's source)");
  show->add_option("--out", sheet, "PNG to write")->capture_default_str();
  show->add_option("--columns", columns, "key images per row")->capture_default_str()->check(CLI::Range(1, 64));
  addJsonFlag(show, show_json);
  show->callback([] {
    const int rc = showMap(dir, sheet, columns, show_recording, show_json);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
