// SPDX-License-Identifier: MIT
// Image folder -> recording; see image_import.hpp.
#include "linenav/drivers/camera/image_import.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "linenav/core/durable_file.hpp"
#include "linenav/drivers/camera/calibration.hpp"
#include "linenav/drivers/camera/image_import_png.hpp"
#include "linenav/drivers/camera/recording.hpp"

namespace linenav::camera {

namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool isImage(const fs::path& p) {
  const std::string ext = lower(p.extension().string());
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm";
}

bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

std::string sizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

// Any 8- or 16-bit image as 8-bit grey.
cv::Mat toGray(const cv::Mat& img, const fs::path& file) {
  cv::Mat eight;
  if (img.depth() == CV_8U) {
    eight = img;
  } else if (img.depth() == CV_16U) {
    img.convertTo(eight, CV_8U, 1.0 / 257.0);
  } else {
    throw ImportError(file.string() + ": unsupported pixel depth (expected 8 or 16 bits per channel)");
  }
  cv::Mat gray;
  switch (eight.channels()) {
    case 1:
      gray = eight;
      break;
    case 3:
      cv::cvtColor(eight, gray, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(eight, gray, cv::COLOR_BGRA2GRAY);
      break;
    default:
      throw ImportError(file.string() + ": " + std::to_string(eight.channels()) +
                        " channels (expected grey, colour or colour with alpha)");
  }
  return gray;
}

// Frame number -> file, refusing two files with the same number.
std::map<std::int64_t, fs::path> byNumber(const std::vector<fs::path>& files, const char* what) {
  std::map<std::int64_t, fs::path> out;
  for (const fs::path& f : files) {
    const std::optional<std::int64_t> n = frameNumber(f);
    if (!n)
      throw ImportError(f.string() + ": no frame number in the " + what +
                        " file name (needed to pair images and poses)");
    const auto [it, inserted] = out.emplace(*n, f);
    if (!inserted) {
      throw ImportError(f.string() + ": frame number " + std::to_string(*n) + " also belongs to " +
                        it->second.string());
    }
  }
  return out;
}

// Poses in image order, paired by frame number.
std::vector<cv::Matx44d> readPoses(const fs::path& dir, const std::vector<fs::path>& images) {
  if (!fs::is_directory(dir)) throw ImportError(dir.string() + ": no such poses folder");
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().filename().string().front() != '.') files.push_back(e.path());
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return naturalLess(a.filename().string(), b.filename().string());
  });
  if (files.size() != images.size()) {
    throw ImportError(dir.string() + ": " + std::to_string(files.size()) + " pose files for " +
                      std::to_string(images.size()) + " images (one 4x4 matrix per image)");
  }
  const std::map<std::int64_t, fs::path> poses = byNumber(files, "pose");
  const std::map<std::int64_t, fs::path> numbered = byNumber(images, "image");
  (void)numbered;  // refuses images that share a number
  std::vector<cv::Matx44d> out;
  out.reserve(images.size());
  for (const fs::path& img : images) {
    const std::int64_t n = *frameNumber(img);
    const auto it = poses.find(n);
    if (it == poses.end()) {
      throw ImportError(img.string() + ": no pose file with frame number " + std::to_string(n) + " in " + dir.string());
    }
    out.push_back(readPoseMatrix(it->second));
  }
  return out;
}

}  // namespace

bool naturalLess(const std::string& a, const std::string& b) noexcept {
  std::size_t i = 0;
  std::size_t j = 0;
  while (i < a.size() && j < b.size()) {
    if (isDigit(a[i]) && isDigit(b[j])) {
      std::size_t ie = i;
      std::size_t je = j;
      while (ie < a.size() && isDigit(a[ie])) ++ie;
      while (je < b.size() && isDigit(b[je])) ++je;
      // Compare values without overflow: strip leading zeros, then longer is larger.
      std::size_t ia = i;
      std::size_t jb = j;
      while (ia + 1 < ie && a[ia] == '0') ++ia;
      while (jb + 1 < je && b[jb] == '0') ++jb;
      if (ie - ia != je - jb) return ie - ia < je - jb;
      const int c = a.compare(ia, ie - ia, b, jb, je - jb);
      if (c != 0) return c < 0;
      if (ie - i != je - j) return ie - i > je - j;  // same value: more leading zeros first
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

std::optional<std::int64_t> frameNumber(const fs::path& file) {
  const std::string stem = file.stem().string();
  std::size_t end = stem.size();
  while (end > 0 && !isDigit(stem[end - 1])) --end;
  if (end == 0) return std::nullopt;
  std::size_t begin = end;
  while (begin > 0 && isDigit(stem[begin - 1])) --begin;
  if (end - begin > 18) return std::nullopt;  // does not fit in 64 bits
  return std::stoll(stem.substr(begin, end - begin));
}

std::vector<fs::path> listImages(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw ImportError(dir.string() + ": no such image folder");
  std::vector<fs::path> out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && isImage(e.path())) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end(), [](const fs::path& a, const fs::path& b) {
    return naturalLess(a.filename().string(), b.filename().string());
  });
  return out;
}

cv::Matx44d readPoseMatrix(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw ImportError(file.string() + ": cannot open pose file");
  std::vector<double> v;
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double x = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || !std::isfinite(x)) {
      throw ImportError(file.string() + ": number " + std::to_string(v.size() + 1) + " = '" + token +
                        "': not a finite number");
    }
    v.push_back(x);
  }
  if (v.size() != 16) {
    throw ImportError(file.string() + ": expected 16 numbers (a 4x4 camera-to-world matrix), found " +
                      std::to_string(v.size()));
  }
  cv::Matx44d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = v[static_cast<std::size_t>(i)];
  if (std::abs(m(3, 0)) > 1e-9 || std::abs(m(3, 1)) > 1e-9 || std::abs(m(3, 2)) > 1e-9 ||
      std::abs(m(3, 3) - 1.0) > 1e-9) {
    throw ImportError(file.string() + ": bottom row must be 0 0 0 1 (a rigid transform)");
  }
  const cv::Matx33d r = m.get_minor<3, 3>(0, 0);
  const double err = cv::norm(r.t() * r - cv::Matx33d::eye(), cv::NORM_INF);
  if (err > 1e-3 || cv::determinant(r) < 0.0) {
    throw ImportError(file.string() + ": the 3x3 rotation part is not a rotation (R^T R deviates from I by " +
                      std::to_string(err) + " or det R < 0)");
  }
  return m;
}

std::vector<core::Pose2> planarPoses(const std::vector<cv::Matx44d>& camera_to_world) {
  cv::Vec3d down(0.0, 0.0, 0.0);
  for (const cv::Matx44d& m : camera_to_world) down += cv::Vec3d(m(0, 1), m(1, 1), m(2, 1));
  int axis = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(down[i]) > std::abs(down[axis])) axis = i;
  }
  // e_a x e_b = e_axis; "up" is -sign(down[axis]) e_axis.
  const int a = (axis + 1) % 3;
  const int b = (axis + 2) % 3;
  const bool up_is_plus = down[axis] < 0.0;
  const int px = up_is_plus ? a : b;
  const int py = up_is_plus ? b : a;
  std::vector<core::Pose2> out;
  out.reserve(camera_to_world.size());
  for (const cv::Matx44d& m : camera_to_world) {
    out.push_back({m(px, 3), m(py, 3), std::atan2(m(py, 2), m(px, 2))});
  }
  return out;
}

namespace {

// The bytes of an input image (a symbolic link to an image is fine: it is the user's input).
std::vector<std::uint8_t> readInput(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ImportError(file.string() + ": cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw ImportError(file.string() + ": read error");
  return bytes;
}

// An 8-bit grey PNG (IHDR colour type 0, bit depth 8): what a recording stores, so its bytes
// can be kept as they are once it decoded.
bool isGray8Png(const std::vector<std::uint8_t>& b) {
  static const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return b.size() > 33 && std::equal(signature, signature + 8, b.begin()) &&
         std::equal(b.begin() + 12, b.begin() + 16, "IHDR") && b[24] == 8 && b[25] == 0;
}

// One frame, ready to write.
struct Prepared {
  std::vector<std::uint8_t> png;
  std::uint64_t fnv1a64 = 0;
  bool copied = false;
};

Prepared prepare(const fs::path& file, cv::Size size, const fs::path& first) {
  std::vector<std::uint8_t> bytes = readInput(file);
  const cv::Mat img = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw ImportError(file.string() + ": cannot be read as an image (corrupt or not an image)");
  if (img.size() != size) {
    throw ImportError(file.string() + ": is " + sizeText(img.size()) + " but " + first.string() + " is " +
                      sizeText(size) + " (all images must have one size)");
  }
  Prepared p;
  if (img.type() == CV_8UC1 && isGray8Png(bytes)) {
    p.png = std::move(bytes);
    p.copied = true;
  } else {
    // The sub filter: files as small as encodeFrame()'s at a quarter of its time
    // (image_import_png.hpp, bench_import BM_ColourStages).
    p.png = encodeGrayPng(toGray(img, file), PngFilter::sub);
  }
  p.fnv1a64 = core::fnv1a64(p.png);
  return p;
}

// Frames prepared by worker threads, handed to the writer in frame order. A worker takes
// the next frame number and waits while it is `window` or more ahead of the writer, so at
// most `window` prepared frames are held. Offline tool, not the per-frame path: a mutex and
// condition variables are the plain tool here.
class FramePipeline {
 public:
  FramePipeline(const std::vector<fs::path>& files, cv::Size size, int threads)
      : files_(files), size_(size), window_(static_cast<std::size_t>(4 * threads)), slots_(window_) {
    workers_.reserve(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) workers_.emplace_back([this] { work(); });
  }
  ~FramePipeline() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    space_.notify_all();
    for (std::thread& t : workers_) t.join();
  }
  FramePipeline(const FramePipeline&) = delete;
  FramePipeline& operator=(const FramePipeline&) = delete;

  // Frame i (called for 0, 1, 2, ... in order); rethrows a worker's error for it.
  Prepared take(std::size_t i) {
    Slot& slot = slots_[i % window_];
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [&] { return slot.full; });
    Slot got = std::move(slot);
    slot = Slot();
    taken_ = i + 1;
    lock.unlock();
    space_.notify_all();
    if (got.error) std::rethrow_exception(got.error);
    return std::move(got.value);
  }

 private:
  struct Slot {
    Prepared value;
    std::exception_ptr error;
    bool full = false;
  };

  void work() {
    while (true) {
      const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
      if (i >= files_.size()) return;
      {
        std::unique_lock lock(mutex_);
        space_.wait(lock, [&] { return stop_ || i < taken_ + window_; });
        if (stop_) return;
      }
      Slot s;
      try {
        s.value = prepare(files_[i], size_, files_.front());
      } catch (...) {
        s.error = std::current_exception();
      }
      s.full = true;
      {
        std::lock_guard lock(mutex_);
        slots_[i % window_] = std::move(s);
      }
      ready_.notify_all();
    }
  }

  const std::vector<fs::path>& files_;
  cv::Size size_;
  std::size_t window_;
  std::vector<Slot> slots_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable space_;
  std::size_t taken_ = 0;
  bool stop_ = false;
  std::atomic<std::size_t> next_{0};
  std::vector<std::thread> workers_;
};

}  // namespace

ImportResult importImages(const ImportOptions& o) {
  if (!(o.rate_hz > 0.0) || !std::isfinite(o.rate_hz)) {
    throw ImportError("rate = " + std::to_string(o.rate_hz) + " Hz: must be > 0");
  }
  ImportResult result;
  result.images = listImages(o.images);
  if (result.images.empty()) {
    throw ImportError(o.images.string() + ": no images (looked for .png, .jpg, .jpeg, .pgm files)");
  }
  std::vector<cv::Matx44d> poses;
  std::vector<core::Pose2> planar;
  if (!o.poses.empty()) {
    poses = readPoses(o.poses, result.images);
    planar = planarPoses(poses);
    result.poses = true;
  }

  // The first image fixes the size; the calibration must agree with it.
  const cv::Mat first = cv::imdecode(readInput(result.images.front()), cv::IMREAD_UNCHANGED);
  if (first.empty()) {
    throw ImportError(result.images.front().string() + ": cannot be read as an image (corrupt or not an image)");
  }
  try {
    result.calibration = readCalibration(o.intrinsics.string(), first.size());
  } catch (const CalibrationError& e) {
    throw ImportError(e.what());
  }
  result.intrinsics = result.calibration.intrinsics;
  const cv::Size calibrated(result.intrinsics.width, result.intrinsics.height);
  if (calibrated != first.size()) {
    throw ImportError(o.intrinsics.string() + ": calibrated for " + sizeText(calibrated) + " images but " +
                      result.images.front().string() + " is " + sizeText(first.size()));
  }

  if (fs::exists(o.out)) throw ImportError(o.out.string() + ": already exists; choose a new recording directory");
  const fs::path target = fs::absolute(o.out);
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  if (ec) throw ImportError(target.parent_path().string() + ": cannot create: " + ec.message());
  // Appended piece by piece: `"." + std::string&&` makes GCC 12 at -O3 (Release) report a
  // bogus -Wrestrict inside basic_string::_M_replace (GCC bug 105329).
  std::string prefix = ".";
  prefix += target.filename().string();
  prefix += ".importing-";
  std::string tmp_name = prefix;
  tmp_name += std::to_string(::getpid());
  const fs::path tmp = target.parent_path() / tmp_name;
  fs::remove_all(tmp, ec);
  try {
    // Private until renamed, so durable by batches (see Durability::batch).
    RecordingWriter writer(tmp.string(), Durability::batch, o.batch_frames);
    // Leftovers of killed imports to this target, older than this one's directory.
    (void)core::removeStaleTemporaries(target.parent_path(), prefix, fs::last_write_time(tmp));
    const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
    result.threads = o.threads > 0 ? o.threads : static_cast<int>(cores);
    FramePipeline pipeline(result.images, first.size(), result.threads);
    const std::size_t n = result.images.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Prepared frame = pipeline.take(i);
      RecordingRow row;
      row.capture_ns = std::llround(1e9 * static_cast<double>(i) / o.rate_hz);
      if (!poses.empty()) {
        row.ground_truth = planar[i];
        row.camera_to_world = poses[i];
      }
      writer.writeEncoded(frame.png, row, frame.fnv1a64);
      ++(frame.copied ? result.copied : result.encoded);
      if (o.progress) o.progress(i + 1, n);
    }
    RecordingMeta meta;
    meta.intrinsics = result.intrinsics;
    meta.source = "images:" + fs::absolute(o.images).string();
    meta.rate_hz = o.rate_hz;
    writer.finish(meta);
    result.frames = writer.frames();
    result.syncs = writer.batchSyncs();
    // Another process may have taken the name meanwhile; rename then fails instead of
    // replacing it, since the target is a non-empty directory or rename refuses.
    if (fs::exists(target)) throw ImportError(o.out.string() + ": appeared during the import; not replaced");
    fs::rename(tmp, target, ec);
    if (ec) throw ImportError(o.out.string() + ": cannot move the finished recording into place: " + ec.message());
    // The rename itself is durable only once the parent directory is.
    // Best effort: the recording is already in place and complete if this fails.
    (void)core::syncPath(target.parent_path().empty() ? fs::path(".") : target.parent_path(), true);
  } catch (const RecordingError& e) {
    fs::remove_all(tmp, ec);
    throw ImportError(e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  return result;
}

}  // namespace linenav::camera
