// SPDX-License-Identifier: MIT
// Re-plugging: the supervisor opens a gamepad when one arrives, reports Disconnected the
// moment it goes, and opens the next one, keeping the e-stop count.
#include "linenav/drivers/usb/gamepad_supervisor.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "linenav/drivers/usb/usb_error.hpp"
#include "linenav/tests/support/wait.hpp"

namespace linenav::usb {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

const Bytes kDriveForward = {0x01, 0x80, 0x00, 0x80, 0x80, 0x08, 0x01, 0x06};  // LB + stick up
const Bytes kEstop = {0x01, 0x80, 0x80, 0x80, 0x80, 0x48, 0x00, 0x06};         // B

// Sends `report` every 8 ms until unplugged, then answers NoDevice.
class PluggedPad final : public GamepadLink {
 public:
  explicit PluggedPad(Bytes report) : report_(std::move(report)) {}
  UsbId id() const override { return {0x046d, 0xc219}; }
  std::string describe() const override { return "plugged fake"; }
  ReadResult read(std::span<std::uint8_t> buffer, core::Duration) override {
    std::this_thread::sleep_for(8ms);
    ReadResult r;
    if (unplugged_->load()) {
      r.status = ReadResult::Status::NoDevice;
      r.error = "LIBUSB_ERROR_NO_DEVICE";
      return r;
    }
    std::copy(report_.begin(), report_.end(), buffer.begin());
    r.status = ReadResult::Status::Ok;
    r.size = report_.size();
    return r;
  }
  std::shared_ptr<std::atomic<bool>> unplugged_ = std::make_shared<std::atomic<bool>>(false);

 private:
  Bytes report_;
};

// The USB bus as the opener sees it: at most one pad plugged in.
class Bus {
 public:
  std::shared_ptr<std::atomic<bool>> plug(Bytes report) {
    std::lock_guard lock(mutex_);
    next_ = std::make_unique<PluggedPad>(std::move(report));
    return next_->unplugged_;
  }
  std::unique_ptr<GamepadLink> open() {
    std::lock_guard lock(mutex_);
    if (!next_) throw UsbError("gamepad usb:auto: no supported gamepad is connected");
    return std::move(next_);
  }

 private:
  std::mutex mutex_;
  std::unique_ptr<PluggedPad> next_;
};

TEST(GamepadSupervisor, ReplugIsFollowedAndUnplugStopsAtOnce) {
  Bus bus;
  GamepadSupervisor sup([&bus] { return bus.open(); }, {}, 10s);  // retries only on arrival here
  ASSERT_TRUE(test::waitFor([&] { return !sup.lastError().empty(); }, 1s));
  EXPECT_NE(sup.lastError().find("no supported gamepad"), std::string::npos) << sup.lastError();
  EXPECT_EQ(sup.output().reason, TeleopReason::NoReport);

  auto unplug = bus.plug(kEstop);  // the teacher presses e-stop...
  sup.deviceArrived();
  ASSERT_TRUE(test::waitFor([&] { return sup.output().estop_requests == 1; }, 1s));
  unplug->store(true);  // ...and the cable comes out
  const auto gone = core::now();
  ASSERT_TRUE(test::waitFor([&] { return sup.output().reason == TeleopReason::Disconnected; }, 1s));
  EXPECT_LT(core::toSeconds(core::now() - gone), 0.1);

  bus.plug(kDriveForward);
  sup.deviceArrived();
  ASSERT_TRUE(test::waitFor([&] { return sup.output().reason == TeleopReason::Moving; }, 1s));
  EXPECT_DOUBLE_EQ(sup.output().command.v, 0.3);
  EXPECT_EQ(sup.output().estop_requests, 1U);  // survived the re-plug
  EXPECT_EQ(sup.connections(), 2U);
}

TEST(GamepadSupervisor, RetriesPeriodicallyWithoutHotplug) {
  Bus bus;
  GamepadSupervisor sup([&bus] { return bus.open(); }, {}, 50ms);
  std::this_thread::sleep_for(30ms);
  bus.plug(kDriveForward);  // no deviceArrived(): found by the periodic retry
  ASSERT_TRUE(test::waitFor([&] { return sup.output().reason == TeleopReason::Moving; }, 1s));
  EXPECT_EQ(sup.connections(), 1U);
}

TEST(GamepadSupervisor, LibusbWiringRejectsABadAddressAndStartsWithoutAPad) {
  UsbContext ctx;
  EXPECT_THROW((void)superviseGamepad(ctx, "usb:xbox"), UsbError);
  auto sup = superviseGamepad(ctx, "usb:auto");
  ASSERT_TRUE(test::waitFor([&] { return !sup->lastError().empty(); }, 1s));
  EXPECT_EQ(sup->output().command.v, 0.0);
  EXPECT_FALSE(sup->output().connected);
}

}  // namespace
}  // namespace linenav::usb
