// SPDX-License-Identifier: MIT
// FakeGigeCamera: ArvGvFakeCamera with a fill-pattern callback that calls a FrameSource.
#include "linenav/drivers/camera/fake_gige.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "linenav/drivers/camera/camera.hpp"

namespace linenav::camera {

namespace {
constexpr std::uint16_t kGvcpPort = 3956;
}

struct FakeGigeCamera::Impl {
  ArvGvFakeCamera* gv = nullptr;
  ArvFakeCamera* fake = nullptr;
  FakeGigeCamera* owner = nullptr;

  static void fill(ArvBuffer* buffer, void* user_data, guint32 /*exposure_us*/, guint32 /*gain*/,
                   ArvPixelFormat format) {
    auto* self = static_cast<Impl*>(user_data);
    // The buffer's received size is only set by Aravis's own patterns; the fake camera
    // sends `payload` bytes of it, which is what the buffer was allocated with.
    void* data = const_cast<void*>(arv_buffer_get_data(buffer, nullptr));
    const std::size_t size = arv_fake_camera_get_payload(self->fake);
    const int w = arv_buffer_get_image_width(buffer);
    const int h = arv_buffer_get_image_height(buffer);
    int type = CV_8UC1;
    if (format == ARV_PIXEL_FORMAT_MONO_16) type = CV_16UC1;
    if (format == ARV_PIXEL_FORMAT_RGB_8_PACKED) type = CV_8UC3;
    cv::Mat frame(h, w, type, data);
    if (data == nullptr || w <= 0 || h <= 0 || size < frame.total() * frame.elemSize()) return;
    self->owner->source_(frame, arv_buffer_get_frame_id(buffer));
    self->owner->served_.fetch_add(1, std::memory_order_relaxed);
  }
};

bool gvcpPortFree(const std::string& ipv4_address) {
  in_addr addr{};
  if (inet_pton(AF_INET, ipv4_address.c_str(), &addr) != 1) return true;  // an interface name; cannot probe
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(kGvcpPort);
  sa.sin_addr = addr;
  const bool free = ::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
  ::close(fd);
  return free;
}

FakeGigeCamera::FakeGigeCamera(FakeGigeOptions options, FrameSource source)
    : options_(std::move(options)), source_(std::move(source)), impl_(std::make_unique<Impl>()) {
  const std::string where = "fake GigE camera on " + options_.address + ": ";
  if (!source_) throw CameraError(where + "no frame source");
  if (options_.width <= 0 || options_.height <= 0 || !(options_.fps > 0.0)) {
    throw CameraError(where + "width, height and fps must be > 0");
  }
  // ArvGvFakeCamera reports success even when its GVCP bind fails, and another device
  // would then answer in its place: check the port ourselves first.
  if (!gvcpPortFree(options_.address)) {
    throw CameraError(where + "UDP port 3956 is already in use (another GigE Vision device or fake camera)");
  }
  impl_->owner = this;
  impl_->gv = arv_gv_fake_camera_new_full(options_.address.c_str(), options_.serial.c_str(),
                                          options_.genicam_file.empty() ? nullptr : options_.genicam_file.c_str());
  if (impl_->gv == nullptr || !arv_gv_fake_camera_is_running(impl_->gv)) {
    if (impl_->gv != nullptr) g_object_unref(impl_->gv);
    impl_->gv = nullptr;
    throw CameraError(where + "cannot start (no interface with that name or address?)");
  }
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(impl_->gv);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, static_cast<guint32>(options_.width));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, static_cast<guint32>(options_.height));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                 static_cast<guint32>(std::lround(1e6 / options_.fps)));
  impl_->fake = fake;
  arv_fake_camera_set_fill_pattern(fake, &Impl::fill, impl_.get());
}

FakeGigeCamera::~FakeGigeCamera() {
  if (impl_ && impl_->gv != nullptr) g_object_unref(impl_->gv);  // joins its thread, closes its sockets
}

FrameSource frameSourceFrom(std::shared_ptr<Camera> camera, std::chrono::nanoseconds timeout,
                            std::shared_ptr<std::atomic<std::uint64_t>> misses) {
  if (!camera) throw CameraError("frame source: no camera");
  if (camera->imageType() != CV_8UC1) throw CameraError("frame source " + camera->describe() + ": not 8-bit gray");
  auto scratch = std::make_shared<cv::Mat>();
  return [camera = std::move(camera), timeout, misses = std::move(misses), scratch](cv::Mat& frame, std::uint64_t) {
    const core::Intrinsics& k = camera->intrinsics();
    const bool direct = frame.type() == CV_8UC1 && frame.cols == k.width && frame.rows == k.height;
    cv::Mat& target = direct ? frame : *scratch;
    if (!direct && (target.cols != k.width || target.rows != k.height)) target.create(k.height, k.width, CV_8UC1);
    const GrabResult r = camera->grab(target, timeout);
    if (!r.ok()) {
      frame.setTo(cv::Scalar::all(0));
      if (misses) misses->fetch_add(1, std::memory_order_relaxed);
      return;
    }
    if (direct) return;
    if (frame.type() == CV_8UC1) {
      cv::resize(target, frame, frame.size(), 0, 0, cv::INTER_AREA);
    } else {
      frame.setTo(cv::Scalar::all(0));  // only 8-bit gray formats carry the source's frames
      if (misses) misses->fetch_add(1, std::memory_order_relaxed);
    }
  };
}

void* FakeGigeCamera::fakeCamera() const noexcept {
  return impl_->gv != nullptr ? arv_gv_fake_camera_get_fake_camera(impl_->gv) : nullptr;
}

}  // namespace linenav::camera
