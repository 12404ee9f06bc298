// SPDX-License-Identifier: MIT
// Calibration files -> core::Intrinsics and back, and the precomputed undistortion maps.
#include "linenav/drivers/camera/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "linenav/core/clock.hpp"
#include "linenav/core/durable_file.hpp"

namespace linenav::camera {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& field, const std::string& what) {
  throw CalibrationError(field.empty() ? path + ": " + what : path + ": " + field + ": " + what);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// "CameraMatrix", "camera_matrix" and "camera-matrix" are one name.
std::string normalized(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c != '_' && c != '-' && c != ' ') out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  }
  return out;
}

enum class Role { Matrix, Distortion, Model, Width, Height, Size, FlatMatrix, FlatDistortion, Metadata, Unknown };

Role roleOf(const std::string& n) {
  static const std::set<std::string> matrix = {"cameramatrix", "k", "mtx", "intrinsicmatrix"};
  static const std::set<std::string> distortion = {
      "distcoeffs", "distcoeff", "distortioncoefficients", "distortioncoeffs", "d", "dist", "distortion"};
  static const std::set<std::string> model = {"distortionmodel", "cameramodel", "model", "lensmodel"};
  static const std::set<std::string> flat_matrix = {"fx", "fy", "cx", "cy"};
  static const std::set<std::string> flat_distortion = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
  // Read past: what calibration tools write beside the intrinsics. NewCameraMatrix, ROI and
  // the projection matrix describe undistorted output; the extractor makes its own.
  static const std::set<std::string> metadata = {"rms",
                                                 "reprojectionerror",
                                                 "avgreprojectionerror",
                                                 "meanreprojectionerror",
                                                 "rmsreprojectionerror",
                                                 "calibrationtime",
                                                 "calibrationdate",
                                                 "date",
                                                 "time",
                                                 "timestamp",
                                                 "flags",
                                                 "calibrationflags",
                                                 "nrofframes",
                                                 "nframes",
                                                 "framecount",
                                                 "views",
                                                 "imagesused",
                                                 "boardwidth",
                                                 "boardheight",
                                                 "boardsize",
                                                 "squaresize",
                                                 "board",
                                                 "pattern",
                                                 "patterntype",
                                                 "fixaspectratio",
                                                 "aspectratio",
                                                 "newcameramatrix",
                                                 "optimalcameramatrix",
                                                 "optimalnewcameramatrix",
                                                 "roi",
                                                 "validroi",
                                                 "validpixroi",
                                                 "rectificationmatrix",
                                                 "projectionmatrix",
                                                 "cameraname",
                                                 "extrinsicparameters",
                                                 "perviewreprojectionerrors",
                                                 "perviewerrors",
                                                 "imagepoints",
                                                 "gridpoints",
                                                 "rvecs",
                                                 "tvecs",
                                                 "stddeviationsintrinsics",
                                                 "stddeviationsextrinsics",
                                                 "comment",
                                                 "notes",
                                                 "description",
                                                 "source",
                                                 "tool",
                                                 "version",
                                                 "serial"};
  if (matrix.count(n) != 0) return Role::Matrix;
  if (distortion.count(n) != 0) return Role::Distortion;
  if (model.count(n) != 0) return Role::Model;
  if (n == "imagewidth" || n == "width") return Role::Width;
  if (n == "imageheight" || n == "height") return Role::Height;
  if (n == "resolution" || n == "imagesize") return Role::Size;
  if (flat_matrix.count(n) != 0) return Role::FlatMatrix;
  if (flat_distortion.count(n) != 0) return Role::FlatDistortion;
  if (metadata.count(n) != 0) return Role::Metadata;
  return Role::Unknown;
}

// A key we do not read may still be where a tool put the distortion: by its value (numbers,
// a list, a map) or by its name.
bool couldHoldDistortion(const std::string& n, const cv::FileNode& node) {
  if (!node.isString()) return true;
  for (const char* word : {"dist", "coef", "model", "lens", "fisheye", "k1", "kb"}) {
    if (n.find(word) != std::string::npos) return true;
  }
  return false;
}

bool isNumber(const cv::FileNode& n) {
  return n.isInt() || n.isReal();
}

std::vector<double> flatNumbers(const cv::FileNode& node, const std::string& path, const std::string& field) {
  std::vector<double> values;
  if (isNumber(node)) {
    values.push_back(static_cast<double>(node));
    return values;
  }
  if (!node.isSeq()) fail(path, field, "expected an array of numbers");
  for (const cv::FileNode& item : node) {
    if (item.isSeq()) {
      for (const cv::FileNode& inner : item) {
        if (!isNumber(inner)) fail(path, field, "expected numbers, found a non-number element");
        values.push_back(static_cast<double>(inner));
      }
    } else if (isNumber(item)) {
      values.push_back(static_cast<double>(item));
    } else {
      fail(path, field, "expected numbers, found a non-number element");
    }
  }
  return values;
}

// A map holding a matrix: an opencv-matrix (rows, cols, dt, data) or the ROS camera_info
// form (rows, cols, data).
std::optional<std::vector<double>> matrixMap(const cv::FileNode& node, const std::string& path,
                                             const std::string& field) {
  if (node["data"].empty()) return std::nullopt;
  for (const std::string& k : node.keys()) {
    if (k != "rows" && k != "cols" && k != "dt" && k != "data" && k != "type_id") {
      fail(path, field + "." + k, "not understood in a matrix (expected rows, cols, dt, data)");
    }
  }
  if (!node["dt"].empty()) {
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
  std::vector<double> data = flatNumbers(node["data"], path, field + ".data");
  if (!node["rows"].empty() && !node["cols"].empty()) {
    if (!node["rows"].isInt() || !node["cols"].isInt()) fail(path, field, "rows and cols must be integers");
    const long rows = static_cast<int>(node["rows"]);
    const long cols = static_cast<int>(node["cols"]);
    if (rows * cols != static_cast<long>(data.size())) {
      fail(path, field,
           "rows x cols = " + std::to_string(rows) + "x" + std::to_string(cols) + " but data holds " +
               std::to_string(data.size()) + " numbers");
    }
  }
  return data;
}

// A map of named numbers, e.g. {fx, fy, cx, cy} or {k1, k2, p1, p2, k3}; any other key is
// refused so that nothing in it is dropped.
std::map<std::string, double> namedNumbers(const cv::FileNode& node, const std::string& path, const std::string& field,
                                           const std::set<std::string>& allowed) {
  std::map<std::string, double> out;
  for (const std::string& k : node.keys()) {
    const std::string n = normalized(k);
    if (allowed.count(n) == 0) fail(path, field + "." + k, "not understood here");
    if (!isNumber(node[k])) fail(path, field + "." + k, "expected a number");
    out[n] = static_cast<double>(node[k]);
  }
  return out;
}

std::vector<double> matrixNumbers(const cv::FileNode& node, const std::string& path, const std::string& key) {
  if (node.isMap()) {
    if (auto m = matrixMap(node, path, key)) return *m;
    const auto named = namedNumbers(node, path, key, {"fx", "fy", "cx", "cy"});
    for (const char* n : {"fx", "fy", "cx", "cy"}) {
      if (named.count(n) == 0) fail(path, key + "." + n, "missing (a map camera matrix needs fx, fy, cx, cy)");
    }
    return {named.at("fx"), 0.0, named.at("cx"), 0.0, named.at("fy"), named.at("cy"), 0.0, 0.0, 1.0};
  }
  return flatNumbers(node, path, key);
}

const std::vector<std::string> kDistortionNames = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};

std::vector<double> distortionNumbers(const cv::FileNode& node, const std::string& path, const std::string& key) {
  if (node.isMap()) {
    if (auto m = matrixMap(node, path, key)) return *m;
    const auto named =
        namedNumbers(node, path, key, std::set<std::string>(kDistortionNames.begin(), kDistortionNames.end()));
    std::vector<double> out(8, 0.0);
    for (std::size_t i = 0; i < kDistortionNames.size(); ++i) {
      if (auto it = named.find(kDistortionNames[i]); it != named.end()) out[i] = it->second;
    }
    return out;
  }
  return flatNumbers(node, path, key);
}

// Everything the keys of one role said, so two keys for the same thing can be compared.
template <typename T>
struct Found {
  std::string key;
  T value;
};

template <typename T>
const Found<T>* single(const std::vector<Found<T>>& found, const std::string& path, const char* what) {
  if (found.empty()) return nullptr;
  for (std::size_t i = 1; i < found.size(); ++i) {
    if (found[i].value != found[0].value) {
      fail(path, found[0].key,
           std::string("and ") + found[i].key + " both give the " + what +
               " and they differ: keep one so the file means one camera");
    }
  }
  return &found[0];
}

// cv::FileStorage reads YAML only with its "%YAML:1.0" first line; a ROS camera_info file
// or a hand-written one has none, so it is added before parsing.
cv::FileStorage openStorage(const std::string& path) {
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "", "cannot open calibration file");
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  const std::size_t start = text.find_first_not_of(" \t\r\n");
  if (start == std::string::npos) fail(path, "", "empty calibration file");
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  int format = cv::FileStorage::FORMAT_YAML;
  if (ext == ".json" || text[start] == '{') {
    format = cv::FileStorage::FORMAT_JSON;
  } else if (ext == ".xml" || text[start] == '<') {
    format = cv::FileStorage::FORMAT_XML;
  } else if (text.compare(start, 5, "%YAML") != 0) {
    text = "%YAML:1.0\n" + text;
  }
  cv::FileStorage fs;
  try {
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | format)) {
      fail(path, "", "not a readable OpenCV YAML/XML/JSON calibration file");
    }
  } catch (const cv::Exception& e) {
    fail(path, "", "parse error: " + e.msg);
  }
  if (!fs.root().isMap()) fail(path, "", "expected a map of keys at the top level");
  return fs;
}

int positiveInt(const cv::FileNode& node, const std::string& path, const std::string& field) {
  if (isNumber(node)) {
    const double v = static_cast<double>(node);
    if (v == std::floor(v) && v > 0 && v < 1e6) return static_cast<int>(v);
    if (v <= 0) fail(path, field, "= " + std::to_string(static_cast<long long>(v)) + ": must be > 0");
  }
  fail(path, field, "expected a positive integer");
}

cv::Size sizeOf(const cv::FileNode& node, const std::string& path, const std::string& key) {
  if (node.isMap()) {
    for (const std::string& k : node.keys()) {
      if (k != "width" && k != "height") fail(path, key + "." + k, "not understood (expected width, height)");
    }
    if (node["width"].empty() || node["height"].empty()) fail(path, key, "expected {width, height}");
    return {positiveInt(node["width"], path, key + ".width"), positiveInt(node["height"], path, key + ".height")};
  }
  const std::vector<double> s = flatNumbers(node, path, key);
  if (s.size() != 2 || s[0] <= 0 || s[1] <= 0 || s[0] != std::floor(s[0]) || s[1] != std::floor(s[1])) {
    fail(path, key, "expected [width, height] as two positive integers");
  }
  return {static_cast<int>(s[0]), static_cast<int>(s[1])};
}

}  // namespace

CalibrationFile readCalibration(const std::string& path, cv::Size fallback_size) {
  const cv::FileStorage fs = openStorage(path);
  CalibrationFile out;

  std::vector<Found<std::vector<double>>> matrices;
  std::vector<Found<std::vector<double>>> distortions;
  std::vector<Found<cv::Size>> sizes;
  std::map<std::string, std::pair<std::string, double>> flat_k;  // fx.. -> (key, value)
  std::map<std::string, std::pair<std::string, double>> flat_d;  // k1.. -> (key, value)
  std::optional<std::pair<std::string, int>> width;
  std::optional<std::pair<std::string, int>> height;
  bool rational = false;

  for (const std::string& key : fs.root().keys()) {
    const cv::FileNode node = fs[key];
    const std::string n = normalized(key);
    switch (roleOf(n)) {
      case Role::Matrix:
        matrices.push_back({key, matrixNumbers(node, path, key)});
        break;
      case Role::Distortion:
        distortions.push_back({key, distortionNumbers(node, path, key)});
        break;
      case Role::Model: {
        if (!node.isString()) fail(path, key, "expected the name of a model (e.g. plumb_bob)");
        const std::string value = static_cast<std::string>(node);
        const std::string v = normalized(value);
        if (v == "rationalpolynomial") {
          rational = true;
        } else if (v != "plumbbob" && v != "radtan" && v != "radialtangential" && v != "pinhole" && v != "opencv" &&
                   v != "brownconrady" && v != "brown") {
          fail(path, key,
               "= " + value +
                   ": only the radial-tangential lens model (plumb_bob, radtan: k1 k2 p1 p2 k3) is supported; "
                   "recalibrate with `linenav camera calibrate` or convert the file");
        }
        break;
      }
      case Role::Width:
        width = {key, positiveInt(node, path, key)};
        break;
      case Role::Height:
        height = {key, positiveInt(node, path, key)};
        break;
      case Role::Size:
        sizes.push_back({key, sizeOf(node, path, key)});
        break;
      case Role::FlatMatrix:
        if (!isNumber(node)) fail(path, key, "expected a number");
        flat_k[n] = {key, static_cast<double>(node)};
        break;
      case Role::FlatDistortion:
        if (!isNumber(node)) fail(path, key, "expected a number");
        flat_d[n] = {key, static_cast<double>(node)};
        break;
      case Role::Metadata:
        out.ignored.push_back(key);
        break;
      case Role::Unknown:
        if (couldHoldDistortion(n, node)) {
          fail(path, key,
               "not understood, and it could hold a lens distortion: refusing the file rather than dropping it "
               "(the distortion is read from dist_coeffs, distortion_coefficients, DistortionCoefficients or D; "
               "rename or remove this key)");
        }
        out.ignored.push_back(key);
        break;
    }
  }

  if (!flat_k.empty()) {
    for (const char* k : {"fx", "fy", "cx", "cy"}) {
      if (flat_k.count(k) == 0) fail(path, k, "missing (fx, fy, cx and cy go together)");
    }
    matrices.push_back({"fx/fy/cx/cy",
                        {flat_k["fx"].second, 0.0, flat_k["cx"].second, 0.0, flat_k["fy"].second, flat_k["cy"].second,
                         0.0, 0.0, 1.0}});
  }
  if (!flat_d.empty()) {
    std::vector<double> d(8, 0.0);
    for (std::size_t i = 0; i < kDistortionNames.size(); ++i) {
      if (auto it = flat_d.find(kDistortionNames[i]); it != flat_d.end()) d[i] = it->second.second;
    }
    distortions.push_back({"k1/k2/p1/p2/k3", d});
  }

  const auto* k_found = single(matrices, path, "camera matrix");
  if (k_found == nullptr) fail(path, "camera_matrix", "missing (also looked for CameraMatrix, K, mtx, fx/fy/cx/cy)");
  const std::string& k_field = k_found->key;
  const std::vector<double>& k = k_found->value;
  if (k.size() != 9) fail(path, k_field, "expected 9 numbers (3x3), found " + std::to_string(k.size()));
  for (double v : k) {
    if (!std::isfinite(v)) fail(path, k_field, "contains a non-finite number");
  }
  if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
    fail(path, k_field, "expected [fx 0 cx; 0 fy cy; 0 0 1] (skew must be 0)");
  }
  core::Intrinsics& in = out.intrinsics;
  in.fx = k[0];
  in.cx = k[2];
  in.fy = k[4];
  in.cy = k[5];
  out.matrix_key = k_field;
  if (!(in.fx > 0.0) || !(in.fy > 0.0)) fail(path, k_field, "focal lengths fx, fy must be > 0");

  // Compared over the modelled length, so [k1 k2 p1 p2] and the same with a zero k3 agree.
  for (auto& d : distortions) {
    if (d.value.size() < 8 && d.value.size() >= 4) d.value.resize(8, 0.0);
  }
  if (const auto* d_found = single(distortions, path, "distortion")) {
    const std::string& d_field = d_found->key;
    const std::vector<double>& d = d_found->value;
    const std::size_t n = d.size();
    if (n != 8 && n != 12 && n != 14) {
      fail(path, d_field, "expected 4, 5, 8, 12 or 14 coefficients, found " + std::to_string(n));
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(d[i])) fail(path, d_field, "contains a non-finite number");
      if (i < 5) {
        in.distortion[i] = d[i];
      } else if (d[i] != 0.0) {
        fail(path, d_field,
             "coefficient " + std::to_string(i) + " is non-zero: only the k1 k2 p1 p2 k3 model is supported" +
                 (rational ? " (the rational model's k4 k5 k6 are not)" : ""));
      }
    }
    out.distortion_key = d_field;
  }

  if (width || height) {
    if (!width) fail(path, "image_width", "missing (" + height->first + " is given)");
    if (!height) fail(path, "image_height", "missing (" + width->first + " is given)");
    sizes.push_back({width->first + "/" + height->first, cv::Size(width->second, height->second)});
  }
  if (const auto* s = single(sizes, path, "image size")) {
    in.width = s->value.width;
    in.height = s->value.height;
    out.size_key = s->key;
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
  return out;
}

core::Intrinsics loadIntrinsics(const std::string& path, cv::Size fallback_size) {
  return readCalibration(path, fallback_size).intrinsics;
}

std::string describeDistortion(const CalibrationFile& file) {
  if (file.distortion_key.empty()) return "none (the file names no distortion)";
  if (!file.intrinsics.hasDistortion()) return "zero (from " + file.distortion_key + ")";
  const auto& d = file.intrinsics.distortion;
  char buf[200];
  std::snprintf(buf, sizeof buf, "k1 %.6g k2 %.6g p1 %.6g p2 %.6g k3 %.6g (from %s)", d[0], d[1], d[2], d[3], d[4],
                file.distortion_key.c_str());
  return buf;
}

void writeCalibration(const std::string& path, const core::Intrinsics& K, const CalibrationReport& report) {
  std::string text;
  try {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "calibration_time" << core::utcIsoNow();
    fs << "source" << report.source;
    fs << "board" << report.board;
    fs << "nr_of_frames" << report.views;
    fs << "image_width" << K.width << "image_height" << K.height;
    fs << "camera_matrix" << cv::Mat(cameraMatrix(K));
    fs << "distortion_model"
       << "plumb_bob";
    fs << "distortion_coefficients"
       << cv::Mat(cv::Matx<double, 5, 1>(K.distortion[0], K.distortion[1], K.distortion[2], K.distortion[3],
                                         K.distortion[4]));
    fs << "avg_reprojection_error" << report.rms_px;
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw CalibrationError(path + ": cannot encode the calibration: " + e.msg);
  }
  core::replaceFileDurably<CalibrationError>(path, text);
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
