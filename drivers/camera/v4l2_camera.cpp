// SPDX-License-Identifier: MIT
// V4l2Camera: device open, format negotiation, mmap streaming and the grab path.
#include "linenav/drivers/camera/v4l2_camera.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "linenav/drivers/camera/device_options.hpp"

namespace linenav::camera {

namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

std::string fourccName(std::uint32_t f) {
  std::string s(4, ' ');
  for (int i = 0; i < 4; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((f >> (8 * i)) & 0xff);
  return s;
}

std::uint32_t fourccFromName(const std::string& s) {
  return v4l2_fourcc(s[0], s[1], s[2], s[3]);
}

bool supported(std::uint32_t f) {
  return f == V4L2_PIX_FMT_GREY || f == V4L2_PIX_FMT_YUYV || f == V4L2_PIX_FMT_UYVY || f == V4L2_PIX_FMT_MJPEG;
}

}  // namespace

V4l2Config parseV4l2Uri(const std::string& uri, const OpenOptions& options) {
  const CameraUri parsed = parseCameraUri(uri);
  if (parsed.scheme != "v4l2") throw CameraError("camera address '" + uri + "': not a v4l2: address");
  DeviceOptions o(uri, parsed.target);
  V4l2Config c;
  c.device = o.target();
  if (c.device.empty() || c.device[0] != '/') {
    throw CameraError("camera address '" + uri + "': expected v4l2:/dev/videoN (an absolute device path)");
  }
  c.width = options.width;
  c.height = options.height;
  c.fps = options.fps;
  c.calibration = options.calibration;
  if (auto v = o.integer("width", 1, 16384)) c.width = static_cast<int>(*v);
  if (auto v = o.integer("height", 1, 16384)) c.height = static_cast<int>(*v);
  if (auto v = o.number("fps", 0.1, 1000.0)) c.fps = *v;
  if (auto v = o.string("fourcc")) {
    if (v->size() != 4 || !supported(fourccFromName(*v))) o.fail("fourcc", *v, "expected GREY, YUYV, UYVY or MJPG");
    c.fourcc = *v;
  }
  if (auto v = o.integer("buffers", 2, 32)) c.buffers = static_cast<int>(*v);
  if (auto v = o.string("exposure_100us")) {
    if (*v != "auto") c.exposure_100us = static_cast<int>(*o.integer("exposure_100us", 1, 100000));
  }
  if (auto v = o.string("calibration")) c.calibration = *v;
  if (auto v = o.boolean("undistort")) c.undistort = *v;
  o.finish();
  if (c.width <= 0 || c.height <= 0) o.fail("width", std::to_string(c.width), "width and height must be > 0");
  if (!(c.fps > 0.0)) o.fail("fps", std::to_string(c.fps), "must be > 0");
  if (c.undistort && c.calibration.empty()) o.fail("undistort", "true", "needs a calibration file");
  return c;
}

V4l2Camera::V4l2Camera(V4l2Config config) : config_(std::move(config)) {
  const std::string where = "camera v4l2:" + config_.device + ": ";
  struct stat st {};
  if (::stat(config_.device.c_str(), &st) != 0) {
    throw CameraError(where + "no such device (" + std::strerror(errno) + ")");
  }
  if (!S_ISCHR(st.st_mode)) throw CameraError(where + "not a character device");
  fd_ = ::open(config_.device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw CameraError(where + "cannot open (" + std::strerror(errno) + ")");
  try {
    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0)
      throw CameraError(where + "not a V4L2 device (VIDIOC_QUERYCAP failed)");
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) throw CameraError(where + "not a video capture device");
    if (!(caps & V4L2_CAP_STREAMING)) throw CameraError(where + "does not support streaming I/O");
    card_ = reinterpret_cast<const char*>(cap.card);

    // Pick the best format the device lists (or the forced one).
    std::vector<std::uint32_t> offered;
    v4l2_fmtdesc desc{};
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    for (desc.index = 0; xioctl(fd_, VIDIOC_ENUM_FMT, &desc) == 0; ++desc.index) offered.push_back(desc.pixelformat);
    std::uint32_t want = 0;
    const std::uint32_t preference[] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_UYVY, V4L2_PIX_FMT_MJPEG};
    if (!config_.fourcc.empty()) {
      want = fourccFromName(config_.fourcc);
    } else {
      for (std::uint32_t p : preference) {
        if (std::find(offered.begin(), offered.end(), p) != offered.end()) {
          want = p;
          break;
        }
      }
    }
    if (want == 0 || std::find(offered.begin(), offered.end(), want) == offered.end()) {
      std::string all;
      for (std::uint32_t f : offered) all += (all.empty() ? "" : ", ") + fourccName(f);
      throw CameraError(where + "no usable pixel format (device offers: " + (all.empty() ? "none" : all) +
                        "; usable: GREY, YUYV, UYVY, MJPG)");
    }
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(config_.width);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(config_.height);
    fmt.fmt.pix.pixelformat = want;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) throw CameraError(where + "VIDIOC_S_FMT failed: " + std::strerror(errno));
    pixelformat_ = fmt.fmt.pix.pixelformat;
    width_ = static_cast<int>(fmt.fmt.pix.width);
    height_ = static_cast<int>(fmt.fmt.pix.height);
    bytesperline_ = fmt.fmt.pix.bytesperline;
    if (!supported(pixelformat_)) throw CameraError(where + "driver chose unusable format " + fourccName(pixelformat_));
    if (bytesperline_ == 0) {
      bytesperline_ = static_cast<std::uint32_t>(width_) * (pixelformat_ == V4L2_PIX_FMT_GREY ? 1U : 2U);
    }

    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(std::lround(config_.fps * 1000.0));
    if (xioctl(fd_, VIDIOC_S_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator != 0) {
      fps_ = static_cast<double>(parm.parm.capture.timeperframe.denominator) / parm.parm.capture.timeperframe.numerator;
    } else {
      fps_ = config_.fps;
    }

    // Exposure: manual when given, else aperture-priority auto. Not every device has these
    // controls, so failures only matter for a requested manual exposure.
    v4l2_control ctl{};
    ctl.id = V4L2_CID_EXPOSURE_AUTO;
    ctl.value = config_.exposure_100us ? V4L2_EXPOSURE_MANUAL : V4L2_EXPOSURE_APERTURE_PRIORITY;
    const bool mode_ok = xioctl(fd_, VIDIOC_S_CTRL, &ctl) == 0;
    if (config_.exposure_100us) {
      ctl.id = V4L2_CID_EXPOSURE_ABSOLUTE;
      ctl.value = *config_.exposure_100us;
      if (!mode_ok || xioctl(fd_, VIDIOC_S_CTRL, &ctl) != 0) {
        throw CameraError(where + "cannot set manual exposure " + std::to_string(*config_.exposure_100us) +
                          " x 100 us: " + std::strerror(errno));
      }
    }

    v4l2_requestbuffers req{};
    req.count = static_cast<std::uint32_t>(config_.buffers);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_REQBUFS, &req) != 0 || req.count < 2) {
      throw CameraError(where + "cannot get mmap buffers: " + std::strerror(errno));
    }
    for (std::uint32_t i = 0; i < req.count; ++i) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      if (xioctl(fd_, VIDIOC_QUERYBUF, &b) != 0) throw CameraError(where + "VIDIOC_QUERYBUF failed");
      void* p = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
      if (p == MAP_FAILED) throw CameraError(where + "mmap failed: " + std::strerror(errno));
      buffers_.push_back({p, b.length});
      if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) throw CameraError(where + "VIDIOC_QBUF failed");
    }
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd_, VIDIOC_STREAMON, &type) != 0)
      throw CameraError(where + "VIDIOC_STREAMON failed: " + std::strerror(errno));
    streaming_ = true;

    if (!config_.calibration.empty()) {
      try {
        intrinsics_ = loadIntrinsics(config_.calibration, cv::Size(width_, height_));
      } catch (const CalibrationError& e) {
        throw CameraError(where + e.what());
      }
      if (intrinsics_.width != width_ || intrinsics_.height != height_) {
        throw CameraError(where + config_.calibration + ": calibrated for " + std::to_string(intrinsics_.width) + "x" +
                          std::to_string(intrinsics_.height) + " but the device delivers " + std::to_string(width_) +
                          "x" + std::to_string(height_));
      }
      if (config_.undistort) {
        undistorter_.emplace(intrinsics_);
        intrinsics_ = undistorter_->output();
      }
    } else {
      intrinsics_.width = width_;
      intrinsics_.height = height_;
    }
  } catch (...) {
    close();
    throw;
  }
}

V4l2Camera::~V4l2Camera() {
  close();
}

void V4l2Camera::close() noexcept {
  if (fd_ < 0) return;
  if (streaming_) {
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    (void)xioctl(fd_, VIDIOC_STREAMOFF, &type);
    streaming_ = false;
  }
  for (const Mapped& m : buffers_) ::munmap(m.start, m.length);
  buffers_.clear();
  ::close(fd_);
  fd_ = -1;
}

GrabResult V4l2Camera::grab(cv::Mat& out, core::Duration timeout) {
  GrabResult r;
  const core::Timestamp deadline = core::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - core::now()).count();
    if (left < 0) {
      ++counters_.timeouts;
      return r;
    }
    pollfd p{fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(left));
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) continue;  // loop re-checks the deadline
    if (n < 0 || (p.revents & (POLLERR | POLLHUP | POLLNVAL))) {
      r.status = GrabResult::Status::Lost;
      r.error = "camera v4l2:" + config_.device + ": device error or unplugged";
      return r;
    }
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
      if (errno == EAGAIN) continue;
      r.status = GrabResult::Status::Lost;
      r.error = "camera v4l2:" + config_.device + ": VIDIOC_DQBUF failed: " + std::strerror(errno);
      return r;
    }
    const core::Timestamp received = core::now();
    bool good = !(b.flags & V4L2_BUF_FLAG_ERROR) && b.index < buffers_.size();
    if (good) {
      const auto* data = static_cast<const std::uint8_t*>(buffers_[b.index].start);
      cv::Mat& dst = undistorter_ ? raw_ : out;
      if (dst.rows != height_ || dst.cols != width_ || dst.type() != CV_8UC1) dst.create(height_, width_, CV_8UC1);
      if (pixelformat_ == V4L2_PIX_FMT_MJPEG) {
        const cv::Mat encoded(1, static_cast<int>(b.bytesused), CV_8UC1, const_cast<std::uint8_t*>(data));
        const cv::Mat decoded = cv::imdecode(encoded, cv::IMREAD_GRAYSCALE);
        good = decoded.rows == height_ && decoded.cols == width_;
        if (good) decoded.copyTo(dst);
      } else if (b.bytesused < bytesperline_ * static_cast<std::uint32_t>(height_ - 1) +
                                   static_cast<std::uint32_t>(width_) * (pixelformat_ == V4L2_PIX_FMT_GREY ? 1U : 2U)) {
        good = false;
      } else if (pixelformat_ == V4L2_PIX_FMT_GREY) {
        cv::Mat(height_, width_, CV_8UC1, const_cast<std::uint8_t*>(data), bytesperline_).copyTo(dst);
      } else {
        // Packed 4:2:2: Y is every other byte, starting at 0 (YUYV) or 1 (UYVY).
        const cv::Mat packed(height_, width_, CV_8UC2, const_cast<std::uint8_t*>(data), bytesperline_);
        const int from_to[] = {pixelformat_ == V4L2_PIX_FMT_YUYV ? 0 : 1, 0};
        cv::mixChannels(&packed, 1, &dst, 1, from_to, 1);
      }
      if (good && undistorter_) undistorter_->apply(raw_, out);
    }
    const bool monotonic = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    const std::int64_t stamp_ns = static_cast<std::int64_t>(b.timestamp.tv_sec) * 1000000000LL +
                                  static_cast<std::int64_t>(b.timestamp.tv_usec) * 1000LL;
    const std::uint32_t sequence = b.sequence;
    if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) {
      r.status = GrabResult::Status::Lost;
      r.error = "camera v4l2:" + config_.device + ": VIDIOC_QBUF failed: " + std::strerror(errno);
      return r;
    }
    if (!good) {
      ++counters_.failed;
      continue;
    }
    // Frames the driver numbered but we never saw were dropped for lack of a free buffer.
    if (have_sequence_ && sequence > last_sequence_ + 1) counters_.underruns += sequence - last_sequence_ - 1;
    last_sequence_ = sequence;
    have_sequence_ = true;
    ++counters_.completed;
    r.status = GrabResult::Status::Ok;
    r.receive_time = received;
    r.capture_time = (monotonic && stamp_ns > 0) ? std::min(received, core::fromNs(stamp_ns)) : received;
    r.sequence = sequence;
    return r;
  }
}

std::string V4l2Camera::describe() const {
  std::ostringstream o;
  o << "v4l2:" << config_.device << " " << card_ << ", " << fourccName(pixelformat_) << " " << width_ << "x" << height_
    << " at " << fps_ << " fps, exposure "
    << (config_.exposure_100us ? std::to_string(*config_.exposure_100us * 100) + " us" : "auto") << ", "
    << buffers_.size() << " buffers";
  if (undistorter_) o << ", undistorted";
  return o.str();
}

}  // namespace linenav::camera
