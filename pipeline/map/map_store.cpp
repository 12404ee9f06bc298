// Saving and loading maps; see map_store.hpp for the layout and the guarantees.
#include "linenav/pipeline/map/map_store.hpp"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cinttypes>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "linenav/core/durable_file.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"

namespace linenav::map {

namespace fs = std::filesystem;

std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::uint8_t b : bytes) {
    h ^= b;
    h *= 0x100000001b3ULL;
  }
  return h;
}

namespace {

constexpr char kMagic[8] = {'L', 'N', 'V', 'L', 'I', 'N', 'E', 'S'};
constexpr std::uint32_t kLinesVersion = 1;
constexpr std::size_t kHeaderBytes = 8 + 4 * 4 + 4 * 2;

std::string errnoText() { return std::strerror(errno); }

std::string hex64(std::uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016" PRIx64, v);
  return buf;
}

void putU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void putF32(std::vector<std::uint8_t>& out, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  putU32(out, v);
}
std::uint32_t getU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
float getF32(const std::uint8_t* p) {
  const std::uint32_t v = getU32(p);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}

std::vector<std::uint8_t> encodeLines(const features::Features& f) {
  const auto count = static_cast<std::uint32_t>(f.segments.size());
  const auto row = static_cast<std::uint32_t>(f.descriptors.empty() ? 0 : f.descriptors.cols);
  if (!f.descriptors.empty() && (f.descriptors.rows != static_cast<int>(count) || f.descriptors.type() != CV_8U)) {
    throw MapError("key image features: descriptors must be CV_8U with one row per segment (" +
                   std::to_string(f.descriptors.rows) + " rows for " + std::to_string(count) + " segments)");
  }
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderBytes + count * (16 + row));
  out.insert(out.end(), kMagic, kMagic + 8);
  putU32(out, kLinesVersion);
  putU32(out, count);
  putU32(out, f.kind == features::DescriptorKind::FastLbd ? 1U : 0U);
  putU32(out, row);
  putU32(out, static_cast<std::uint32_t>(f.width));
  putU32(out, static_cast<std::uint32_t>(f.height));
  for (const features::Segment& s : f.segments) {
    putF32(out, s.a.x);
    putF32(out, s.a.y);
    putF32(out, s.b.x);
    putF32(out, s.b.y);
  }
  for (int r = 0; r < f.descriptors.rows; ++r) {
    const std::uint8_t* p = f.descriptors.ptr<std::uint8_t>(r);
    out.insert(out.end(), p, p + row);
  }
  return out;
}

features::Features decodeLines(const std::vector<std::uint8_t>& bytes, const core::Intrinsics& K, std::size_t expected,
                               const std::string& where) {
  auto bad = [&](const std::string& what) -> MapError { return MapError(where + ": " + what); };
  if (bytes.size() < kHeaderBytes) throw bad("truncated: " + std::to_string(bytes.size()) + " bytes, header needs 32");
  if (std::memcmp(bytes.data(), kMagic, 8) != 0) throw bad("not a linenav lines file (bad magic at byte 0)");
  const std::uint32_t version = getU32(bytes.data() + 8);
  if (version != kLinesVersion) {
    throw bad("lines format version " + std::to_string(version) + " (byte 8): this build reads version " +
              std::to_string(kLinesVersion));
  }
  const std::uint32_t count = getU32(bytes.data() + 12);
  const std::uint32_t kind = getU32(bytes.data() + 16);
  const std::uint32_t row = getU32(bytes.data() + 20);
  if (kind > 1) throw bad("descriptor kind " + std::to_string(kind) + " at byte 16: expected 0 or 1");
  if (count != expected) {
    throw bad(std::to_string(count) + " segments in the file (byte 12) but map.yaml says " + std::to_string(expected));
  }
  const std::size_t need = kHeaderBytes + static_cast<std::size_t>(count) * (16 + row);
  if (bytes.size() != need) {
    throw bad("size " + std::to_string(bytes.size()) + " bytes, " + std::to_string(count) + " segments of " +
              std::to_string(row) + "-byte descriptors need " + std::to_string(need));
  }
  features::Features f;
  f.kind = kind == 1 ? features::DescriptorKind::FastLbd : features::DescriptorKind::OpenCvLbd;
  f.width = static_cast<int>(getU32(bytes.data() + 24));
  f.height = static_cast<int>(getU32(bytes.data() + 28));
  f.segments.reserve(count);
  const std::uint8_t* p = bytes.data() + kHeaderBytes;
  for (std::uint32_t i = 0; i < count; ++i, p += 16) {
    const cv::Point2f a(getF32(p), getF32(p + 4));
    const cv::Point2f b(getF32(p + 8), getF32(p + 12));
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y) || a == b) {
      throw bad("segment " + std::to_string(i) + " at byte " + std::to_string(p - bytes.data()) +
                " has degenerate or non-finite endpoints");
    }
    f.segments.push_back(features::makeSegment(a, b, K));
  }
  f.descriptors.create(static_cast<int>(count), static_cast<int>(row), CV_8U);
  for (std::uint32_t i = 0; i < count && row > 0; ++i, p += row) {
    std::memcpy(f.descriptors.ptr<std::uint8_t>(static_cast<int>(i)), p, row);
  }
  return f;
}

// Writes a whole file and fsyncs it.
void writeFileSynced(const fs::path& path, std::span<const std::uint8_t> bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw MapError(path.string() + ": cannot create: " + errnoText());
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = errnoText();
      ::close(fd);
      throw MapError(path.string() + ": write failed: " + why);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const std::string why = errnoText();
    ::close(fd);
    throw MapError(path.string() + ": fsync failed: " + why);
  }
  if (::close(fd) != 0) throw MapError(path.string() + ": close failed: " + errnoText());
}

void fsyncDir(const fs::path& dir) { core::syncPathOrThrow<MapError>(dir, true); }

std::vector<std::uint8_t> readFile(const fs::path& path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapError(path.string() + ": cannot open (named by map.yaml " + field + ")");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw MapError(path.string() + ": read error");
  return bytes;
}

void verify(const fs::path& path, const std::vector<std::uint8_t>& bytes, std::uint64_t size, const std::string& sum,
            const std::string& field) {
  if (bytes.size() != size) {
    throw MapError(path.string() + ": " + std::to_string(bytes.size()) + " bytes but map.yaml " + field + ".bytes says " +
                   std::to_string(size) + (bytes.size() < size ? " (truncated)" : " (extra data)"));
  }
  const std::string actual = hex64(fnv1a64(bytes));
  if (actual != sum) {
    throw MapError(path.string() + ": checksum mismatch: FNV-1a 64 of the file is " + actual + " but map.yaml " + field +
                   ".fnv1a64 says " + sum + " (the file is corrupted)");
  }
}

std::string keyName(int id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", id);
  return buf;
}

void emitPose(YAML::Emitter& y, const core::Pose2& p) {
  y << YAML::Key << "pose" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "x" << YAML::Value << p.x
    << YAML::Key << "y" << YAML::Value << p.y << YAML::Key << "theta" << YAML::Value << p.theta << YAML::EndMap;
}

std::string renderYaml(const Map& map, const std::vector<std::pair<std::size_t, std::uint64_t>>& lines,
                       const std::vector<std::pair<std::size_t, std::uint64_t>>& images) {
  const core::Intrinsics& K = map.intrinsics();
  const MapParams& p = map.params();
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y.SetFloatPrecision(9);
  y << YAML::Comment("linenav map: key images of a taught path (Sec. II-C); see pipeline/map/map_store.hpp");
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << "linenav-map";
  y << YAML::Key << "version" << YAML::Value << kMapFormatVersion;
  y << YAML::Key << "intrinsics" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "width" << YAML::Value << K.width << YAML::Key << "height" << YAML::Value << K.height;
  y << YAML::Key << "fx" << YAML::Value << K.fx << YAML::Key << "fy" << YAML::Value << K.fy;
  y << YAML::Key << "cx" << YAML::Value << K.cx << YAML::Key << "cy" << YAML::Value << K.cy;
  y << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginMap;
  static const char* const names[5] = {"k1", "k2", "p1", "p2", "k3"};
  for (std::size_t i = 0; i < 5; ++i) y << YAML::Key << names[i] << YAML::Value << K.distortion[i];
  y << YAML::EndMap << YAML::EndMap;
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
    y << YAML::Key << "lines" << YAML::Value << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "file" << YAML::Value << ("keys/" + keyName(k.id) + ".lines");
    y << YAML::Key << "bytes" << YAML::Value << lines[i].first;
    y << YAML::Key << "fnv1a64" << YAML::Value << hex64(lines[i].second) << YAML::EndMap;
    if (images[i].first > 0) {
      y << YAML::Key << "image" << YAML::Value << YAML::Flow << YAML::BeginMap;
      y << YAML::Key << "file" << YAML::Value << ("keys/" + keyName(k.id) + ".png");
      y << YAML::Key << "bytes" << YAML::Value << images[i].first;
      y << YAML::Key << "fnv1a64" << YAML::Value << hex64(images[i].second) << YAML::EndMap;
    }
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "edges" << YAML::Value << YAML::BeginSeq;
  for (const Edge& e : map.edges()) {
    y << YAML::Flow << YAML::BeginMap << YAML::Key << "from" << YAML::Value << e.from << YAML::Key << "to"
      << YAML::Value << e.to << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

// Removes a directory tree, ignoring errors (used for leftovers only).
void removeQuietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

// A file next to map.yaml with its size and checksum, as map.yaml refers to it.
struct BlobRef {
  std::string file;
  std::uint64_t bytes = 0;
  std::string fnv1a64;
};

BlobRef readBlobRef(core::YamlReader& parent, const std::string& key) {
  BlobRef b;
  core::YamlReader r = parent.section(key);
  r.require("file", b.file, core::nonEmpty());
  r.require("bytes", b.bytes);
  r.require("fnv1a64", b.fnv1a64, core::nonEmpty());
  r.finish();
  return b;
}

std::vector<std::uint8_t> readVerified(const fs::path& path, const BlobRef& ref, const std::string& field) {
  std::vector<std::uint8_t> data = readFile(path, field + ".file");
  verify(path, data, ref.bytes, ref.fnv1a64, field);
  return data;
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
    fs::create_directory(tmp / "keys");
    std::vector<std::pair<std::size_t, std::uint64_t>> lines(map.size());
    std::vector<std::pair<std::size_t, std::uint64_t>> images(map.size(), {0, 0});
    std::vector<std::uint8_t> png;
    for (std::size_t i = 0; i < map.size(); ++i) {
      const KeyImage& k = map.keyImages()[i];
      const std::vector<std::uint8_t> bytes = encodeLines(k.features);
      writeFileSynced(tmp / "keys" / (keyName(k.id) + ".lines"), bytes);
      lines[i] = {bytes.size(), fnv1a64(bytes)};
      if (options.images && !k.image.empty()) {
        if (!cv::imencode(".png", k.image, png)) throw MapError("key image " + std::to_string(k.id) + ": PNG encoding failed");
        writeFileSynced(tmp / "keys" / (keyName(k.id) + ".png"), png);
        images[i] = {png.size(), fnv1a64(png)};
      }
    }
    const std::string yaml = renderYaml(map, lines, images);
    writeFileSynced(tmp / "map.yaml",
                    std::span(reinterpret_cast<const std::uint8_t*>(yaml.data()), yaml.size()));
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

Map loadMap(const fs::path& dir, const LoadOptions& options) {
  const fs::path yaml_path = dir / "map.yaml";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw MapError(dir.string() + ": no such map directory");
  if (!fs::exists(yaml_path, ec)) throw MapError(yaml_path.string() + ": missing (not a linenav map directory)");
  core::YamlReader root = core::YamlReader::fromFile(yaml_path.string());

  std::string format;
  root.require("format", format);
  if (format != "linenav-map") root.fail("format", "is '" + format + "', expected linenav-map");
  int version = 0;
  root.require("version", version);
  if (version != kMapFormatVersion) {
    root.fail("version", "unknown map format version " + std::to_string(version) + ": this build reads version " +
                             std::to_string(kMapFormatVersion));
  }

  core::Intrinsics K;
  {
    core::YamlReader r = root.section("intrinsics");
    r.require("width", K.width, core::inRange(16, 8192));
    r.require("height", K.height, core::inRange(16, 8192));
    r.require("fx", K.fx, core::greaterThan(0.0));
    r.require("fy", K.fy, core::greaterThan(0.0));
    r.require("cx", K.cx);
    r.require("cy", K.cy);
    core::YamlReader d = r.section("distortion");
    static const char* const names[5] = {"k1", "k2", "p1", "p2", "k3"};
    for (std::size_t i = 0; i < 5; ++i) d.get(names[i], K.distortion[i]);
    d.finish();
    r.finish();
  }
  if (options.camera) checkIntrinsics(K, *options.camera, yaml_path.string());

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
  std::size_t with_arc = 0;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    core::YamlReader& r = keys[i];
    KeyImage k;
    int id = -1;
    r.require("id", id);
    if (id != static_cast<int>(i)) r.fail("id", "key image ids must be 0, 1, 2, ... in order; expected " + std::to_string(i));
    r.require("frame", k.frame, core::atLeast(0));
    r.get("time_s", k.time_s);
    if (r.has("pose")) {
      core::Pose2 pose;
      core::YamlReader pr = r.section("pose");
      pr.require("x", pose.x);
      pr.require("y", pose.y);
      pr.require("theta", pose.theta);
      pr.finish();
      k.pose = pose;
    }
    // Taught distance; absent from maps written before the field (filled in below).
    if (r.has("arc_m")) {
      double arc = 0.0;
      r.require("arc_m", arc, core::atLeast(0.0));
      if (i > 0 && (!map.key(static_cast<int>(i) - 1).arc_m || arc < *map.key(static_cast<int>(i) - 1).arc_m)) {
        r.fail("arc_m", "must be given for every key image and never decrease along the route");
      }
      k.arc_m = arc;
      ++with_arc;
    } else if (with_arc > 0) {
      r.fail("arc_m", "missing, but the key images before it have one");
    }
    int segments = 0;
    r.require("segments", segments, core::atLeast(0));
    const std::string lines_field = "key_images[" + std::to_string(i) + "].lines";
    const BlobRef lines = readBlobRef(r, "lines");
    const fs::path lines_path = dir / lines.file;
    const std::vector<std::uint8_t> data = readVerified(lines_path, lines, lines_field);
    k.features = decodeLines(data, K, static_cast<std::size_t>(segments), lines_path.string());
    if (k.features.kind != p.descriptor) {
      throw MapError(lines_path.string() + ": descriptor kind differs from map.yaml parameters.descriptor = " +
                     std::string(toString(p.descriptor)));
    }
    if (r.has("image")) {
      const BlobRef image = readBlobRef(r, "image");
      if (options.images) {
        const std::string image_field = "key_images[" + std::to_string(i) + "].image";
        const fs::path image_path = dir / image.file;
        const std::vector<std::uint8_t> png = readVerified(image_path, image, image_field);
        k.image = cv::imdecode(png, cv::IMREAD_GRAYSCALE);
        if (k.image.empty()) throw MapError(image_path.string() + ": not a decodable PNG");
      }
    }
    r.finish();
    map.addKeyImage(std::move(k));
  }

  std::vector<core::YamlReader> edges = root.sequence("edges", false);
  for (std::size_t i = 0; i < edges.size(); ++i) {
    Edge e;
    edges[i].require("from", e.from);
    edges[i].require("to", e.to);
    edges[i].finish();
    try {
      map.connect(e.from, e.to);
    } catch (const MapError& err) {
      edges[i].fail("from", err.what());
    }
  }
  root.finish();
  if (with_arc == 0) {
    const std::vector<double> arc = arcFromKeyPoses(map);
    for (std::size_t i = 0; i < arc.size(); ++i) map.key(static_cast<int>(i)).arc_m = arc[i];
  }
  return map;
}

}  // namespace linenav::map
