// SPDX-License-Identifier: MIT
// Saving and loading maps; see map_store.hpp for the layout and the guarantees.
#include "linenav/pipeline/map/map_store.hpp"

#include <fcntl.h>
#include <opencv2/imgcodecs.hpp>
#include <stdio.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cinttypes>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "linenav/core/durable_file.hpp"
#include "linenav/core/intrinsics_yaml.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/pipeline/map/map_blobs.hpp"

namespace linenav::map {

namespace fs = std::filesystem;

std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) noexcept {
  return core::fnv1a64(bytes);
}

namespace {

std::string errnoText() { return std::strerror(errno); }

using core::hex64;
using detail::BlobReader;
using detail::BlobWriter;
using detail::decodeLines;
using detail::encodeLines;

void fsyncDir(const fs::path& dir) { core::syncPathOrThrow<MapError>(dir, true); }

std::string keyName(int id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", id);
  return buf;
}

void emitPose(YAML::Emitter& y, const core::Pose2& p) {
  y << YAML::Key << "pose" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "x" << YAML::Value << p.x
    << YAML::Key << "y" << YAML::Value << p.y << YAML::Key << "theta" << YAML::Value << p.theta << YAML::EndMap;
}

// Blob references of one key image in map.yaml (empty image: none stored).
struct KeyBlobs {
  std::string lines;
  std::string image;
};

std::string renderYaml(const Map& map, const std::vector<KeyBlobs>& files, const BlobWriter& blobs) {
  const core::Intrinsics& K = map.intrinsics();
  const MapParams& p = map.params();
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y.SetFloatPrecision(9);
  y << YAML::Comment("linenav map: key images of a taught path (Sec. II-C); see pipeline/map/map_store.hpp");
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << "linenav-map";
  y << YAML::Key << "version" << YAML::Value << kMapFormatVersion;
  y << YAML::Key << "manifest" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "key_images" << YAML::Value << map.size();
  y << YAML::Key << "edges" << YAML::Value << map.edges().size();
  blobs.emit(y);
  y << YAML::EndMap;
  y << YAML::Key << "intrinsics" << YAML::Value;
  core::writeIntrinsics(y, K);
  y << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "min_three_view_matches" << YAML::Value << p.min_three_view_matches;
  y << YAML::Key << "min_inlier_ratio" << YAML::Value << p.min_inlier_ratio;
  y << YAML::Key << "descriptor" << YAML::Value << toString(p.descriptor);
  y << YAML::Key << "min_length_px" << YAML::Value << p.min_length_px;
  y << YAML::Key << "describe_smoothing_px" << YAML::Value << p.describe_smoothing_px;
  y << YAML::Key << "source" << YAML::Value << p.source;
  y << YAML::EndMap;
  y << YAML::Key << "key_images" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const KeyImage& k = map.keyImages()[i];
    y << YAML::BeginMap;
    y << YAML::Key << "id" << YAML::Value << k.id;
    y << YAML::Key << "frame" << YAML::Value << k.frame;
    y << YAML::Key << "time_s" << YAML::Value << k.time_s;
    if (k.pose) emitPose(y, *k.pose);
    if (k.arc_m) y << YAML::Key << "arc_m" << YAML::Value << *k.arc_m;
    y << YAML::Key << "segments" << YAML::Value << k.features.size();
    y << YAML::Key << "lines" << YAML::Value << files[i].lines;
    if (!files[i].image.empty()) y << YAML::Key << "image" << YAML::Value << files[i].image;
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "edges" << YAML::Value << YAML::BeginSeq;
  for (const Edge& e : map.edges()) {
    y << YAML::Flow << YAML::BeginMap << YAML::Key << "from" << YAML::Value << e.from << YAML::Key << "to"
      << YAML::Value << e.to << YAML::Key << "route" << YAML::Value << e.route;
    if (e.length_m) y << YAML::Key << "length_m" << YAML::Value << *e.length_m;
    if (e.time_s) y << YAML::Key << "time_s" << YAML::Value << *e.time_s;
    if (e.step) {
      y << YAML::Key << "step" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "x" << YAML::Value
        << e.step->x << YAML::Key << "y" << YAML::Value << e.step->y << YAML::Key << "theta" << YAML::Value
        << e.step->theta << YAML::EndMap;
    }
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  if (map.start()) {
    y << YAML::Key << "start" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "map" << YAML::Value << map.start()->map;
    y << YAML::Key << "key_image" << YAML::Value << map.start()->key_image;
    y << YAML::Key << "matches" << YAML::Value << map.start()->matches;
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  return core::sealYaml(std::string(y.c_str()) + "\n");
}

// Removes a directory tree, ignoring errors (used for leftovers only).
void removeQuietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

// A {x, y, theta} section of map.yaml (a key image's pose, an edge's step), every field required.
core::Pose2 readPose(core::YamlReader& r, const char* key) {
  core::Pose2 pose;
  core::YamlReader pr = r.section(key);
  pr.require("x", pose.x);
  pr.require("y", pose.y);
  pr.require("theta", pose.theta);
  pr.finish();
  return pose;
}

// The seal of map.yaml failed: a map of an older format gets told how to rebuild it.
[[noreturn]] void refuseUnsealed(const std::string& yaml_path, const std::string& text, const core::SealCheck& seal) {
  const std::string rebuild = "rebuild it from its recording: linenav map build RECORDING MAP";
  if (!core::hasSealLine(text)) {
    int version = 0;
    std::string source;
    try {
      const YAML::Node root = YAML::Load(text);
      version = root["version"].as<int>(0);
      source = root["parameters"]["source"].as<std::string>("");
    } catch (const YAML::Exception&) {
      version = 0;
    }
    if (version == 1) {  // the only unsealed format; 2 and 3 are sealed, so damaged here
      throw MapError(yaml_path + ": version: map format version " + std::to_string(version) +
                     " has no checksum or manifest, so damage to it cannot be detected; this build reads versions 2 "
                     "and " +
                     std::to_string(kMapFormatVersion) + ": " + rebuild +
                     (source.empty() ? std::string() : " (it was built from " + source + ")"));
    }
  }
  throw MapError(yaml_path + ": " + seal.field + ": " + seal.what + "; " + rebuild);
}

}  // namespace

void saveMap(const Map& map, const fs::path& dir_in, const SaveOptions& options) {
  if (dir_in.empty()) throw MapError("map directory: empty path");
  const fs::path dir = fs::absolute(dir_in).lexically_normal();
  const fs::path target = dir.has_filename() ? dir : dir.parent_path();
  const fs::path parent = target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) throw MapError(parent.string() + ": not a directory (parent of the map)");
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec)) throw MapError(target.string() + ": exists and is not a directory");
    if (!fs::is_empty(target, ec) && !fs::exists(target / "map.yaml", ec)) {
      throw MapError(target.string() + ": exists, is not empty and holds no map.yaml; refusing to replace it");
    }
  }

  std::random_device rd;
  const fs::path tmp = parent / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                                 std::to_string(rd()));
  try {
    fs::create_directory(tmp);
    // Leftovers of killed saves of this map; stamped by the file system's clock, like them.
    (void)core::removeStaleTemporaries(parent, "." + target.filename().string() + ".tmp-", fs::last_write_time(tmp));
    fs::create_directory(tmp / "keys");
    BlobWriter blobs(tmp);
    std::vector<KeyBlobs> files(map.size());
    std::vector<std::uint8_t> png;
    for (std::size_t i = 0; i < map.size(); ++i) {
      const KeyImage& k = map.keyImages()[i];
      files[i].lines = blobs.add("keys/" + keyName(k.id) + ".lines", encodeLines(k.features));
      if (options.images && !k.image.empty()) {
        if (!cv::imencode(".png", k.image, png)) throw MapError("key image " + std::to_string(k.id) + ": PNG encoding failed");
        files[i].image = blobs.add("keys/" + keyName(k.id) + ".png", png);
      }
    }
    const std::string yaml = renderYaml(map, files, blobs);
    if (const std::string why = core::writeWholeFile(
            tmp / "map.yaml", std::span(reinterpret_cast<const std::uint8_t*>(yaml.data()), yaml.size()),
            core::WriteSync::fsync);
        !why.empty()) {
      throw MapError((tmp / "map.yaml").string() + ": " + why);
    }
    fsyncDir(tmp / "keys");
    fsyncDir(tmp);

    if (fs::exists(target, ec)) {
      // Swap atomically so readers see the old or the new map, then drop the old one.
      if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
        throw MapError(target.string() + ": cannot replace the existing map: " + errnoText());
      }
      fsyncDir(parent);
      removeQuietly(tmp);
    } else {
      if (::rename(tmp.c_str(), target.c_str()) != 0) {
        throw MapError(target.string() + ": cannot rename " + tmp.string() + " into place: " + errnoText());
      }
      fsyncDir(parent);
    }
  } catch (const fs::filesystem_error& e) {
    removeQuietly(tmp);
    throw MapError(std::string("saving map ") + target.string() + ": " + e.what());
  } catch (...) {
    removeQuietly(tmp);
    throw;
  }
}

namespace {

// map.yaml of the map in `dir`, its seal verified: what is parsed is exactly what saveMap
// wrote, without the seal.
core::YamlReader readSealedYaml(const fs::path& dir) {
  const fs::path yaml_file = dir / "map.yaml";
  const std::string yaml_path = yaml_file.string();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw MapError(dir.string() + ": no such map directory");
  if (!fs::exists(fs::symlink_status(yaml_file, ec)))
    throw MapError(yaml_path + ": missing (not a linenav map directory)");
  core::CheckedFile file = core::readSmallFile(yaml_file, 256ULL << 20);
  if (!file.error.empty()) throw MapError(file.error);
  const std::string text(file.bytes.begin(), file.bytes.end());
  const core::SealCheck seal = core::checkSeal(text);
  if (!seal.ok) refuseUnsealed(yaml_path, text, seal);
  return core::YamlReader::fromString(text.substr(0, seal.body_bytes), yaml_path);
}

}  // namespace

StoredKeyImage readKeyImage(const fs::path& dir, int id) {
  const std::string yaml_path = (dir / "map.yaml").string();
  core::YamlReader root = readSealedYaml(dir);
  core::YamlReader manifest = root.section("manifest");
  BlobReader blobs(dir, yaml_path, manifest.sequence("blobs", false));
  std::vector<core::YamlReader> keys = root.sequence("key_images");
  if (id < 0 || static_cast<std::size_t>(id) >= keys.size()) {
    throw MapError(yaml_path + ": no key image " + std::to_string(id) + " (it lists " + std::to_string(keys.size()) +
                   ")");
  }
  core::YamlReader& r = keys[static_cast<std::size_t>(id)];
  StoredKeyImage out;
  int stored_id = -1;
  r.require("id", stored_id);
  if (stored_id != id) r.fail("id", "key image ids must be 0, 1, 2, ... in order; expected " + std::to_string(id));
  r.require("frame", out.frame, core::atLeast(0));
  r.require("segments", out.segments, core::atLeast(0));
  std::string image_file;
  r.get("image", image_file, core::nonEmpty());
  if (image_file.empty()) return out;
  const std::string field = "key_images[" + std::to_string(id) + "].image";
  const std::vector<std::uint8_t> png = blobs.read(image_file, field);
  out.image = cv::imdecode(png, cv::IMREAD_GRAYSCALE);
  if (out.image.empty()) throw MapError((dir / image_file).string() + ": not a decodable PNG");
  return out;
}

Map loadMap(const fs::path& dir, const LoadOptions& options) {
  const std::string yaml_path = (dir / "map.yaml").string();
  core::YamlReader root = readSealedYaml(dir);

  std::string format;
  root.require("format", format);
  if (format != "linenav-map") root.fail("format", "is '" + format + "', expected linenav-map");
  int version = 0;
  root.require("version", version);
  // Version 2 is version 3 without route names on the edges, join figures or `start`: it
  // loads as the single route kDefaultRoute.
  if (version != kMapFormatVersion && version != 2) {
    root.fail("version", "unknown map format version " + std::to_string(version) +
                             ": this build reads versions 2 and " + std::to_string(kMapFormatVersion));
  }

  std::size_t manifest_keys = 0;
  std::size_t manifest_edges = 0;
  core::YamlReader manifest = root.section("manifest");
  manifest.require("key_images", manifest_keys);
  manifest.require("edges", manifest_edges);
  BlobReader blobs(dir, yaml_path, manifest.sequence("blobs", false));
  manifest.finish();

  const core::Intrinsics K = core::readIntrinsics(root.section("intrinsics"));
  if (options.camera) checkIntrinsics(K, *options.camera, yaml_path);

  MapParams p;
  {
    core::YamlReader r = root.section("parameters");
    r.get("min_three_view_matches", p.min_three_view_matches, core::atLeast(1));
    r.get("min_inlier_ratio", p.min_inlier_ratio, core::inRange(0.0, 1.0));
    std::string descriptor = "fast_lbd";
    r.get("descriptor", descriptor, core::oneOf({"fast_lbd", "opencv_lbd"}));
    p.descriptor = descriptor == "fast_lbd" ? features::DescriptorKind::FastLbd : features::DescriptorKind::OpenCvLbd;
    r.get("min_length_px", p.min_length_px, core::greaterThan(0.0));
    // Absent from maps written before descriptors could be smoothed: those were not.
    r.get("describe_smoothing_px", p.describe_smoothing_px, core::inRange(0.0, 10.0));
    r.get("source", p.source);
    r.finish();
  }

  Map map(K, p);
  std::vector<core::YamlReader> keys = root.sequence("key_images");
  if (keys.size() != manifest_keys) {
    throw MapError(yaml_path + ": manifest.key_images = " + std::to_string(manifest_keys) + " but key_images lists " +
                   std::to_string(keys.size()));
  }
  std::size_t with_arc = 0;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    core::YamlReader& r = keys[i];
    KeyImage k;
    int id = -1;
    r.require("id", id);
    if (id != static_cast<int>(i)) r.fail("id", "key image ids must be 0, 1, 2, ... in order; expected " + std::to_string(i));
    r.require("frame", k.frame, core::atLeast(0));
    r.get("time_s", k.time_s);
    if (r.has("pose")) k.pose = readPose(r, "pose");
    // Taught distance; absent from maps written before the field (filled in below).
    if (r.has("arc_m")) {
      double arc = 0.0;
      r.require("arc_m", arc, core::atLeast(0.0));
      // Version 3: each route counts its own distance; checked along the edges below.
      if (i > 0 && (!map.key(static_cast<int>(i) - 1).arc_m ||
                    (version == 2 && arc < *map.key(static_cast<int>(i) - 1).arc_m))) {
        r.fail("arc_m", "must be given for every key image and never decrease along the route");
      }
      k.arc_m = arc;
      ++with_arc;
    } else if (with_arc > 0) {
      r.fail("arc_m", "missing, but the key images before it have one");
    }
    int segments = 0;
    r.require("segments", segments, core::atLeast(0));
    const std::string field = "key_images[" + std::to_string(i) + "]";
    std::string lines_file;
    r.require("lines", lines_file, core::nonEmpty());
    const std::vector<std::uint8_t> data = blobs.read(lines_file, field + ".lines");
    const std::string lines_path = (dir / lines_file).string();
    k.features = decodeLines(data, K, static_cast<std::size_t>(segments), lines_path);
    if (k.features.kind != p.descriptor) {
      throw MapError(lines_path + ": descriptor kind differs from map.yaml parameters.descriptor = " +
                     std::string(toString(p.descriptor)));
    }
    std::string image_file;
    r.get("image", image_file, core::nonEmpty());
    if (!image_file.empty()) {
      if (options.images) {
        const std::vector<std::uint8_t> png = blobs.read(image_file, field + ".image");
        k.image = cv::imdecode(png, cv::IMREAD_GRAYSCALE);
        if (k.image.empty()) throw MapError((dir / image_file).string() + ": not a decodable PNG");
      } else {
        blobs.check(image_file, field + ".image");
      }
    }
    r.finish();
    map.addKeyImage(std::move(k));
  }

  std::vector<core::YamlReader> edges = root.sequence("edges", false);
  if (edges.size() != manifest_edges) {
    throw MapError(yaml_path + ": manifest.edges = " + std::to_string(manifest_edges) + " but edges lists " +
                   std::to_string(edges.size()));
  }
  for (std::size_t i = 0; i < edges.size(); ++i) {
    Edge e;
    core::YamlReader& r = edges[i];
    r.require("from", e.from);
    r.require("to", e.to);
    if (version >= 3) {
      r.require("route", e.route, core::nonEmpty());
      if (r.has("length_m")) {
        double v = 0.0;
        r.require("length_m", v, core::atLeast(0.0));
        e.length_m = v;
      }
      if (r.has("time_s")) {
        double v = 0.0;
        r.require("time_s", v, core::atLeast(0.0));
        e.time_s = v;
      }
      if (r.has("step")) e.step = readPose(r, "step");
    }
    r.finish();
    try {
      map.connect(e);
    } catch (const MapError& err) {
      r.fail("from", err.what());
    }
    // Within a route the taught distance grows along the edge (a join carries its own).
    if (version >= 3 && !e.length_m) {
      const std::optional<double>& a = map.key(e.from).arc_m;
      const std::optional<double>& b = map.key(e.to).arc_m;
      if (a && b && *b < *a) {
        r.fail("to", "key image " + std::to_string(e.to) + " has arc_m " + std::to_string(*b) + " < " +
                         std::to_string(*a) + " of key image " + std::to_string(e.from) +
                         ": arc_m must never decrease along a route");
      }
    }
  }
  if (version >= 3 && root.has("start")) {
    RouteStart start;
    core::YamlReader r = root.section("start");
    r.require("map", start.map, core::nonEmpty());
    r.require("key_image", start.key_image, core::atLeast(0));
    r.require("matches", start.matches, core::atLeast(0));
    r.finish();
    map.setStart(std::move(start));
  }
  blobs.finish();
  root.finish();
  // A map without distances but with poses gets them from the poses along its chain (the
  // polyline through the key images in id order): maps written before arc_m existed, and a
  // single route built without them. A graph of several routes keeps none.
  bool chain_in_id_order = map.edges().size() + 1 == map.size();
  for (std::size_t i = 0; chain_in_id_order && i < map.edges().size(); ++i) {
    chain_in_id_order = map.edges()[i].from == static_cast<int>(i) && map.edges()[i].to == static_cast<int>(i) + 1;
  }
  if (with_arc == 0 && chain_in_id_order) {
    const std::vector<double> arc = arcFromKeyPoses(map);
    for (std::size_t i = 0; i < arc.size(); ++i) map.key(static_cast<int>(i)).arc_m = arc[i];
  }
  return map;
}

}  // namespace linenav::map
