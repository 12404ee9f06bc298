// Image folder -> recording; see image_import.hpp.
#include "linenav/drivers/camera/image_import.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "linenav/core/durable_file.hpp"
#include "linenav/drivers/camera/calibration.hpp"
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
  auto read = [](const fs::path& file) {
    const cv::Mat img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    if (img.empty()) throw ImportError(file.string() + ": cannot be read as an image (corrupt or not an image)");
    return toGray(img, file);
  };
  cv::Mat first = read(result.images.front());
  try {
    result.intrinsics = loadIntrinsics(o.intrinsics.string(), first.size());
  } catch (const CalibrationError& e) {
    throw ImportError(e.what());
  }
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
  std::string tmp_name = ".";
  tmp_name += target.filename().string();
  tmp_name += ".importing-";
  tmp_name += std::to_string(::getpid());
  const fs::path tmp = target.parent_path() / tmp_name;
  fs::remove_all(tmp, ec);
  try {
    // Durable: every frame and row is on disk before recording.yaml is, and that before the
    // rename, so a crash never leaves something at the target that loads half-written.
    RecordingWriter writer(tmp.string(), /*durable=*/true);
    for (std::size_t i = 0; i < result.images.size(); ++i) {
      const cv::Mat gray = i == 0 ? first : read(result.images[i]);
      if (gray.size() != first.size()) {
        throw ImportError(result.images[i].string() + ": is " + sizeText(gray.size()) + " but " +
                          result.images.front().string() + " is " + sizeText(first.size()) +
                          " (all images must have one size)");
      }
      RecordingRow row;
      row.capture_ns = std::llround(1e9 * static_cast<double>(i) / o.rate_hz);
      if (!poses.empty()) {
        row.ground_truth = planar[i];
        row.camera_to_world = poses[i];
      }
      writer.write(gray, row);
      if (o.progress) o.progress(i + 1, result.images.size());
    }
    RecordingMeta meta;
    meta.intrinsics = result.intrinsics;
    meta.source = "images:" + fs::absolute(o.images).string();
    meta.rate_hz = o.rate_hz;
    writer.finish(meta);
    result.frames = writer.frames();
    // Another process may have taken the name meanwhile; rename then fails instead of
    // replacing it, since the target is a non-empty directory or rename refuses.
    if (fs::exists(target)) throw ImportError(o.out.string() + ": appeared during the import; not replaced");
    fs::rename(tmp, target, ec);
    if (ec) throw ImportError(o.out.string() + ": cannot move the finished recording into place: " + ec.message());
    // The rename itself is durable only once the parent directory is.
    // Best effort: the recording is already in place and complete if this fails.
    (void)core::syncPath(target.parent_path().empty() ? fs::path(".") : target.parent_path(), true);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  return result;
}

}  // namespace linenav::camera
