// SPDX-License-Identifier: MIT
// percep_probe: single-frame measurement of line detection and matching on the poses of a
// recorded repeat trace (the CSV of `linenav demo --trace PREFIX`, PREFIX_repeat.csv).
//
// The path is taught once per extractor setting (as `linenav demo` does), then every
// `stride`-th pose of the trace between --from and --to metres along the path is rendered
// through sim::PerturbedView (with the trace's v, omega for motion blur) and matched with the
// key image nearest in pose (k) and its neighbours. For each variant it prints per frame the
// lines found and the two-view matches with k-1, k, k+1, and, as a false-match probe, with a
// key image far away (k+8 or k-8), then the means. Variants are comma-separated key=value
// lists over ExtractorOptions and Match2Options (see apply() below); "base" is the defaults.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "linenav/drivers/sim/perturb.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

using namespace linenav;

namespace {

struct Variant {
  std::string name;
  features::ExtractorOptions ex;
  matching::Match2Options match;
  std::string ex_key;  // extractor settings only: variants sharing it share a map
};

Variant parseVariant(const std::string& spec) {
  Variant v;
  v.name = spec;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "base" || item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("variant item without '=': " + item);
    const std::string k = item.substr(0, eq);
    const double x = std::stod(item.substr(eq + 1));
    bool ex = true;
    if (k == "sigma") v.ex.sigma = static_cast<float>(x);
    else if (k == "grad") v.ex.gradient_threshold = static_cast<int>(x);
    else if (k == "anchor") v.ex.anchor_threshold = static_cast<int>(x);
    else if (k == "minlen") v.ex.min_length_px = static_cast<float>(x);
    else if (k == "nfa") v.ex.nfa_validation = x != 0.0;
    else if (k == "fit") v.ex.line_fit_error = x;
    else if (k == "columns") v.ex.fast_lbd.columns = static_cast<int>(x);
    else if (k == "bw") v.ex.fast_lbd.band_width = static_cast<int>(x);
    else if (k == "presmooth") v.ex.describe_smoothing = x;
    else {
      ex = false;
      if (k == "ratio") v.match.ratio = x;
      else if (k == "maxd") v.match.max_distance_fraction = x;
      else if (k == "mutual") v.match.mutual = x != 0.0;
      else if (k == "rot") v.match.rotation_tolerance = x;
      else if (k == "cons") v.match.min_consistency = x;
      else if (k == "topo") v.match.topological = x != 0.0;
      else throw std::invalid_argument("unknown variant key: " + k);
    }
    if (ex) v.ex_key += item + ",";
  }
  return v;
}

struct Row {
  double t, x, y, theta, along, v, omega;
};

std::vector<Row> readTrace(const std::string& path, double from, double to, int stride) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string h;
    while (std::getline(ss, h, ',')) head.push_back(h);
  }
  auto col = [&](const std::string& n) {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == n) return i;
    throw std::runtime_error(path + ": no column " + n);
  };
  const std::size_t ct = col("t"), cx = col("x"), cy = col("y"), cth = col("theta"), ca = col("along"), cv = col("v"),
                    cw = col("omega");
  std::vector<Row> out;
  int n = 0;
  Row prev{};
  bool have_prev = false;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) f.push_back(c);
    Row r{std::stod(f[ct]), std::stod(f[cx]), std::stod(f[cy]), std::stod(f[cth]), std::stod(f[ca]),
          std::stod(f[cv]), std::stod(f[cw])};
    // Stationary repeats of the same pose (lost and stopped) add nothing.
    if (have_prev && std::abs(r.x - prev.x) < 1e-5 && std::abs(r.y - prev.y) < 1e-5 &&
        std::abs(r.theta - prev.theta) < 1e-5)
      continue;
    prev = r;
    have_prev = true;
    if (r.along < from || r.along > to) continue;
    if (n++ % stride == 0) out.push_back(r);
  }
  return out;
}

int nearestKey(const map::Map& m, const core::Pose2& p) {
  int best = 0;
  double best_c = 1e18;
  for (const map::KeyImage& k : m.keyImages()) {
    if (!k.pose) continue;
    const double dp = std::hypot(k.pose->x - p.x, k.pose->y - p.y);
    const double dth = std::abs(core::wrapAngle(k.pose->theta - p.theta));
    const double c = dp + 0.5 * dth;
    if (c < best_c) {
      best_c = c;
      best = k.id;
    }
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"single-frame line matching probe on a repeat trace"};
  std::string world_name = "corridor";
  std::string perturb;
  std::string trace;
  double from = 0.0;
  double to = 1e9;
  int stride = 1;
  bool verbose = false;
  std::vector<std::string> variants{"base"};
  app.add_option("--world", world_name);
  app.add_option("--perturb", perturb);
  app.add_option("--trace", trace)->required();
  app.add_option("--from", from);
  app.add_option("--to", to);
  app.add_option("--stride", stride);
  app.add_option("--variant", variants);
  app.add_flag("--verbose", verbose);
  CLI11_PARSE(app, argc, argv);

  const sim::WorldDesc world = sim::loadWorld(sim::findWorld(world_name));
  const core::Intrinsics K = sim::defaultIntrinsics();
  const sim::CameraMount mount;
  const std::vector<Row> rows = readTrace(trace, from, to, stride);
  std::fprintf(stderr, "%zu frames\n", rows.size());
  std::map<std::string, map::Map> maps;

  for (const std::string& spec : variants) {
    const Variant v = parseVariant(spec);
    if (!maps.count(v.ex_key)) {
      sim_loop::TeachOptions teach;
      teach.fps = 6.0;
      teach.builder.extractor = v.ex;
      sim_loop::TeachResult tr = sim_loop::teach(world, K, mount, teach);
      std::fprintf(stderr, "taught [%s]: %zu key images\n", v.ex_key.c_str(), tr.map.size());
      maps.emplace(v.ex_key, std::move(tr.map));
    }
    const map::Map& m = maps.at(v.ex_key);
    features::ExtractorOptions eo = v.ex;
    eo.descriptor = m.params().descriptor;
    features::Extractor ex(K, eo);
    matching::Matcher matcher(v.match);
    sim::PerturbedView view(world, sim::parsePerturbations(perturb), K, mount);
    cv::Mat gray(K.height, K.width, CV_8UC1);
    features::Features f;
    std::vector<matching::Match> out;
    double s_lines = 0, s_prev = 0, s_k = 0, s_next = 0, s_far = 0, s_best = 0;
    int low = 0;
    const int nk = static_cast<int>(m.size());
    for (const Row& r : rows) {
      sim::PoseSample s;
      s.pose = {r.x, r.y, r.theta};
      s.velocity = {r.v, r.omega};
      s.time_s = r.t;
      view.render(s, gray);
      ex.extract(gray, f);
      const int k = nearestKey(m, s.pose);
      auto count = [&](int id) {
        if (id < 0 || id >= nk) return 0;
        matcher.match2(f, m.key(id).features, out);
        return static_cast<int>(out.size());
      };
      const int cp = count(k - 1), ck = count(k), cn = count(k + 1);
      const int cf = count(k + 8 < nk ? k + 8 : k - 8);
      const int best = std::max({cp, ck, cn});
      if (best < 8) ++low;
      s_lines += f.size();
      s_prev += cp;
      s_k += ck;
      s_next += cn;
      s_far += cf;
      s_best += best;
      if (verbose) {
        std::printf("  %-28s along %6.2f th %+.3f k %2d lines %3zu  k-1 %3d k %3d k+1 %3d far %2d\n", v.name.c_str(),
                    r.along, r.theta, k, f.size(), cp, ck, cn, cf);
      }
    }
    const double n = std::max<double>(1.0, static_cast<double>(rows.size()));
    std::printf("%-40s lines %6.1f  k-1 %5.1f  k %5.1f  k+1 %5.1f  best %5.1f  far %4.1f  frames<8 %d/%zu\n",
                v.name.c_str(), s_lines / n, s_prev / n, s_k / n, s_next / n, s_best / n, s_far / n, low, rows.size());
    std::fflush(stdout);
  }
  return 0;
}
