// SPDX-License-Identifier: MIT
// `linenav localize MAP RECORDING [--json]`: initial localization (Sec. II-D) of every frame
// of a recording against a map: per frame the chosen I_P and I_N (map ids and the teach
// frames they came from), the match counts, and a summary. When the map was built from this
// very recording (its source), the summary also says how often the chosen pair brackets the
// frame: key(I_P).frame <= frame <= key(I_N).frame; and how often it is that pair or one of
// its two neighbouring pairs ("adjacent": key(I_P - 1).frame <= frame <= key(I_N + 1).frame).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "command.hpp"
#include "linenav/core/config.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/map_store.hpp"

namespace linenav::tools {

namespace {

namespace fs = std::filesystem;

int localize(const std::string& map_dir, const std::string& recording, bool json) {
  const camera::RecordingReader rec(recording);
  map::LoadOptions load;
  load.camera = rec.meta().intrinsics;  // refuses a map made for another camera
  load.images = false;
  const map::Map m = map::loadMap(map_dir, load);

  features::ExtractorOptions xo;
  xo.descriptor = m.params().descriptor;  // descriptors of the map's kind, or nothing matches
  xo.min_length_px = static_cast<float>(m.params().min_length_px);
  features::Extractor extractor(m.intrinsics(), xo);
  map::LocalizerParams lp;
  lp.min_matches = core::NavigationConfig{}.min_matches;
  map::Localizer localizer(m, lp);

  std::error_code ec;
  const bool same_source = fs::equivalent(fs::path(m.params().source), fs::path(recording), ec);
  const int last = static_cast<int>(m.size()) - 1;
  auto frameOf = [&](int id) { return m.key(std::clamp(id, 0, last)).frame; };

  nlohmann::json frames = nlohmann::json::array();
  if (!json) {
    std::printf("%zu key images in %s; %zu frames in %s\n", m.size(), map_dir.c_str(), rec.size(), recording.c_str());
    std::printf(" frame lines  I_P (frame)  I_N (frame)  best  n_best n_second%s\n", same_source ? "  bracket" : "");
  }
  cv::Mat gray(m.intrinsics().height, m.intrinsics().width, CV_8UC1);
  features::Features f;
  int localized = 0;
  int bracketed = 0;
  int adjacent = 0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    rec.frame(i, gray);
    extractor.extract(gray, f);
    const map::InitialResult r = localizer.initial(f);
    const int frame = static_cast<int>(i);
    bool in_pair = false;
    bool near_pair = false;
    if (r.ok) {
      ++localized;
      in_pair = frameOf(r.placement.I_P) <= frame && frame <= frameOf(r.placement.I_N);
      near_pair = frameOf(r.placement.I_P - 1) <= frame && frame <= frameOf(r.placement.I_N + 1);
      bracketed += in_pair ? 1 : 0;
      adjacent += near_pair ? 1 : 0;
    }
    if (json) {
      nlohmann::json j{{"frame", frame},
                       {"lines", f.size()},
                       {"ok", r.ok},
                       {"best", r.best},
                       {"best_matches", r.best_matches},
                       {"second_matches", r.second_matches}};
      if (r.ok) {
        j["I_P"] = r.placement.I_P;
        j["I_N"] = r.placement.I_N;
        j["I_P_frame"] = m.key(r.placement.I_P).frame;
        j["I_N_frame"] = m.key(r.placement.I_N).frame;
        if (same_source) {
          j["brackets"] = in_pair;
          j["adjacent"] = near_pair;
        }
      }
      frames.push_back(std::move(j));
    } else if (r.ok) {
      std::printf("%6d %5zu %4d (%5d) %4d (%5d) %5d %7d %8d%s\n", frame, f.size(), r.placement.I_P,
                  m.key(r.placement.I_P).frame, r.placement.I_N, m.key(r.placement.I_N).frame, r.best, r.best_matches,
                  r.second_matches, same_source ? (in_pair ? "  yes" : (near_pair ? "  adjacent" : "  no")) : "");
    } else {
      std::printf("%6d %5zu  not localized (best %d with %d matches)\n", frame, f.size(), r.best, r.best_matches);
    }
  }
  const int n = static_cast<int>(rec.size());
  auto pct = [n](int k) { return n > 0 ? 100.0 * k / n : 0.0; };
  if (json) {
    nlohmann::json summary{{"frames", n}, {"key_images", m.size()}, {"localized", localized}};
    if (same_source) {
      summary["brackets"] = bracketed;
      summary["brackets_or_adjacent"] = adjacent;
    }
    std::printf("%s\n", nlohmann::json{{"frames", frames}, {"summary", summary}}.dump(1).c_str());
  } else {
    std::printf("localized %d of %d frames (%.1f %%)\n", localized, n, pct(localized));
    if (same_source) {
      std::printf("pair brackets the frame: %d (%.1f %%); brackets or adjacent: %d (%.1f %%)\n", bracketed,
                  pct(bracketed), adjacent, pct(adjacent));
    }
  }
  return 0;
}

}  // namespace

void register_localize(CLI::App& app) {
  auto* cmd = app.add_subcommand("localize", "Initial localization of every frame of a recording in a map");
  static std::string map_dir;
  static std::string recording;
  static bool json = false;
  cmd->add_option("MAP", map_dir, "map directory")->required();
  cmd->add_option("RECORDING", recording, "recording directory")->required();
  cmd->add_flag("--json", json, "one JSON document: per-frame results and the summary");
  cmd->callback([] {
    try {
      const int rc = localize(map_dir, recording, json);
      if (rc != 0) exitWith(rc);
    } catch (const CLI::RuntimeError&) {
      throw;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "linenav localize: %s\n", e.what());
      exitWith(1);
    }
  });
}

}  // namespace linenav::tools
