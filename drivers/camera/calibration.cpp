// Calibration files -> core::Intrinsics, and the precomputed undistortion maps.
#include "linenav/drivers/camera/calibration.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace linenav::camera {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& field, const std::string& what) {
  throw CalibrationError(field.empty() ? path + ": " + what : path + ": " + field + ": " + what);
}

bool isJson(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".json";
}

// Reads a numeric sequence (possibly nested one level, as rows) into a flat vector.
std::vector<double> flatNumbers(const cv::FileNode& node, const std::string& path, const std::string& field) {
  std::vector<double> values;
  if (node.isReal() || node.isInt()) {
    values.push_back(static_cast<double>(node));
    return values;
  }
  if (!node.isSeq()) fail(path, field, "expected an array of numbers");
  for (const cv::FileNode& item : node) {
    if (item.isSeq()) {
      for (const cv::FileNode& inner : item) {
        if (!inner.isReal() && !inner.isInt()) fail(path, field, "expected numbers, found a non-number element");
        values.push_back(static_cast<double>(inner));
      }
    } else if (item.isReal() || item.isInt()) {
      values.push_back(static_cast<double>(item));
    } else {
      fail(path, field, "expected numbers, found a non-number element");
    }
  }
  return values;
}

// A matrix field: an !!opencv-matrix (YAML/XML) or a plain (nested) array.
std::vector<double> readMatrix(const cv::FileStorage& fs, const std::string& path, const std::string& field) {
  const cv::FileNode node = fs[field];
  if (node.empty() || node.isNone()) fail(path, field, "missing");
  if (node.isMap()) {
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception& e) {
      fail(path, field, std::string("not a readable matrix (") + e.msg + ")");
    }
    if (m.empty()) fail(path, field, "not a readable matrix (expected rows, cols, dt, data)");
    cv::Mat d;
    m.convertTo(d, CV_64F);
    return std::vector<double>(d.begin<double>(), d.end<double>());
  }
  return flatNumbers(node, path, field);
}

const char* firstPresent(const cv::FileStorage& fs, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    const cv::FileNode node = fs[n];
    if (!node.empty() && !node.isNone()) return n;
  }
  return nullptr;
}

int readPositiveInt(const cv::FileStorage& fs, const std::string& path, const char* field) {
  const cv::FileNode node = fs[field];
  if (!node.isInt()) fail(path, field, "expected a positive integer");
  const int v = static_cast<int>(node);
  if (v <= 0) fail(path, field, "= " + std::to_string(v) + ": must be > 0");
  return v;
}

}  // namespace

core::Intrinsics loadIntrinsics(const std::string& path, cv::Size fallback_size) {
  {
    std::ifstream probe(path);
    if (!probe) fail(path, "", "cannot open calibration file");
  }
  cv::FileStorage fs;
  try {
    // FORMAT_AUTO picks YAML, XML or JSON from the extension / content.
    if (!fs.open(path, cv::FileStorage::READ | (isJson(path) ? cv::FileStorage::FORMAT_JSON : 0))) {
      fail(path, "", "not a readable OpenCV YAML/XML/JSON calibration file");
    }
  } catch (const cv::Exception& e) {
    fail(path, "", "parse error: " + e.msg);
  }

  const char* k_field = firstPresent(fs, {"camera_matrix", "CameraMatrix"});
  const char* d_field = firstPresent(fs, {"distortion_coefficients", "DistortionCoefficients"});
  if (k_field == nullptr) fail(path, "camera_matrix", "missing (also looked for CameraMatrix)");

  const std::vector<double> k = readMatrix(fs, path, k_field);
  if (k.size() != 9) fail(path, k_field, "expected 9 numbers (3x3), found " + std::to_string(k.size()));
  for (double v : k) {
    if (!std::isfinite(v)) fail(path, k_field, "contains a non-finite number");
  }
  if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
    fail(path, k_field, "expected [fx 0 cx; 0 fy cy; 0 0 1] (skew must be 0)");
  }

  core::Intrinsics in;
  in.fx = k[0];
  in.cx = k[2];
  in.fy = k[4];
  in.cy = k[5];
  if (!(in.fx > 0.0) || !(in.fy > 0.0)) fail(path, k_field, "focal lengths fx, fy must be > 0");

  if (d_field != nullptr) {
    const std::vector<double> d = readMatrix(fs, path, d_field);
    const std::size_t n = d.size();
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
      fail(path, d_field, "expected 4, 5, 8, 12 or 14 coefficients, found " + std::to_string(n));
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(d[i])) fail(path, d_field, "contains a non-finite number");
      if (i < 5) {
        in.distortion[i] = d[i];
      } else if (d[i] != 0.0) {
        fail(path, d_field,
             "coefficient " + std::to_string(i) + " is non-zero: only the k1 k2 p1 p2 k3 model is supported");
      }
    }
  }

  if (firstPresent(fs, {"image_width"}) != nullptr || firstPresent(fs, {"image_height"}) != nullptr) {
    in.width = readPositiveInt(fs, path, "image_width");
    in.height = readPositiveInt(fs, path, "image_height");
  } else if (firstPresent(fs, {"ImageSize"}) != nullptr) {
    const std::vector<double> s = flatNumbers(fs["ImageSize"], path, "ImageSize");
    if (s.size() != 2 || s[0] <= 0 || s[1] <= 0 || s[0] != std::floor(s[0]) || s[1] != std::floor(s[1])) {
      fail(path, "ImageSize", "expected [width, height] as two positive integers");
    }
    in.width = static_cast<int>(s[0]);
    in.height = static_cast<int>(s[1]);
  } else if (fallback_size.width > 0 && fallback_size.height > 0) {
    in.width = fallback_size.width;
    in.height = fallback_size.height;
  } else {
    fail(path, "image_width", "missing, and no image size was given by the camera");
  }
  if (in.cx < 0.0 || in.cx > in.width || in.cy < 0.0 || in.cy > in.height) {
    fail(path, k_field,
         "principal point (" + std::to_string(in.cx) + ", " + std::to_string(in.cy) + ") lies outside the " +
             std::to_string(in.width) + "x" + std::to_string(in.height) + " image");
  }
  return in;
}

cv::Matx33d cameraMatrix(const core::Intrinsics& i) {
  return cv::Matx33d(i.fx, 0.0, i.cx, 0.0, i.fy, i.cy, 0.0, 0.0, 1.0);
}

Undistorter::Undistorter(const core::Intrinsics& distorted, double alpha) : input_(distorted) {
  if (!distorted.valid()) throw CalibrationError("undistortion: the camera intrinsics are not valid (fx, fy > 0)");
  const cv::Size size(distorted.width, distorted.height);
  const cv::Mat k(cameraMatrix(distorted));
  const cv::Mat d(std::vector<double>(distorted.distortion.begin(), distorted.distortion.end()), true);
  cv::Mat new_k = k.clone();
  if (alpha >= 0.0) new_k = cv::getOptimalNewCameraMatrix(k, d, size, std::min(alpha, 1.0), size);
  cv::initUndistortRectifyMap(k, d, cv::Mat(), new_k, size, CV_16SC2, map1_, map2_);
  output_ = distorted;
  output_.fx = new_k.at<double>(0, 0);
  output_.fy = new_k.at<double>(1, 1);
  output_.cx = new_k.at<double>(0, 2);
  output_.cy = new_k.at<double>(1, 2);
  output_.distortion.fill(0.0);
}

void Undistorter::apply(const cv::Mat& in, cv::Mat& out) const {
  // remap() calls out.create(map size, in type): a no-op when `out` already fits, so the
  // caller's preallocated buffer is written in place.
  cv::remap(in, out, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar());
}

}  // namespace linenav::camera
