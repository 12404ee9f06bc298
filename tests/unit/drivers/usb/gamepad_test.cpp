// SPDX-License-Identifier: MIT
// The reader thread over a fake link that replays recorded reports and injects errors.
#include "linenav/drivers/usb/gamepad.hpp"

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

// Each step is returned by one read(): bytes, a timeout, NoDevice or an error. When the
// script runs out, reads time out (a pad that went silent) or repeat the last report
// every `repeat` (a pad that keeps talking).
struct Step {
  ReadResult::Status status = ReadResult::Status::Ok;
  Bytes bytes;
};

class FakeLink final : public GamepadLink {
 public:
  FakeLink(UsbId id, std::vector<Step> script, std::optional<Bytes> repeat = std::nullopt)
      : id_(id), script_(script.begin(), script.end()), repeat_(std::move(repeat)) {}
  UsbId id() const override { return id_; }
  std::string describe() const override { return "fake link"; }

  ReadResult read(std::span<std::uint8_t> buffer, core::Duration timeout) override {
    std::optional<Step> step;
    std::optional<Bytes> repeat;
    {
      std::lock_guard lock(mutex_);
      if (!script_.empty()) {
        step = script_.front();
        script_.pop_front();
      }
      repeat = repeat_;
      ++reads_;
    }
    if (!step) {
      if (repeat) {
        std::this_thread::sleep_for(8ms);  // a HID pad repeating its report
        step = Step{ReadResult::Status::Ok, *repeat};
      } else {
        std::this_thread::sleep_for(timeout);
        return {};
      }
    }
    ReadResult r;
    r.status = step->status;
    if (step->status == ReadResult::Status::Ok) {
      std::copy(step->bytes.begin(), step->bytes.end(), buffer.begin());
      r.size = step->bytes.size();
      std::this_thread::sleep_for(4ms);  // the interrupt interval
    } else if (step->status == ReadResult::Status::Timeout) {
      std::this_thread::sleep_for(timeout);
    } else {
      r.error = step->status == ReadResult::Status::NoDevice ? "LIBUSB_ERROR_NO_DEVICE" : "LIBUSB_ERROR_IO";
    }
    return r;
  }

  void push(Step s) {
    std::lock_guard lock(mutex_);
    script_.push_back(std::move(s));
  }
  void stopRepeating() {
    std::lock_guard lock(mutex_);
    repeat_.reset();
  }

 private:
  UsbId id_;
  std::mutex mutex_;
  std::deque<Step> script_;
  std::optional<Bytes> repeat_;
  int reads_ = 0;
};

const UsbId kF710D{0x046d, 0xc219};
const UsbId kXbox{0x045e, 0x028e};

// F710 DirectInput report with LB (dead-man) held and the left stick pushed fully up.
const Bytes kDriveForward = {0x01, 0x80, 0x00, 0x80, 0x80, 0x08, 0x01, 0x06};
const Bytes kNeutral = {0x01, 0x80, 0x80, 0x80, 0x80, 0x08, 0x00, 0x06};
const Bytes kEstop = {0x01, 0x80, 0x00, 0x80, 0x80, 0x48, 0x01, 0x06};  // B + LB

TEST(Gamepad, RecordedReportsDriveTheRobot) {
  auto link = std::make_unique<FakeLink>(kF710D, std::vector<Step>{{ReadResult::Status::Ok, kNeutral}}, kDriveForward);
  Gamepad pad(std::move(link));
  EXPECT_EQ(pad.model(), GamepadModel::F710DirectInput);
  ASSERT_TRUE(test::waitFor([&] { return pad.output().reason == TeleopReason::Moving; }, 1s));
  const TeleopOutput o = pad.output();
  EXPECT_DOUBLE_EQ(o.command.v, 0.3);
  EXPECT_DOUBLE_EQ(o.command.omega, 0.0);
  EXPECT_GE(pad.counters().reports, 2U);
}

TEST(Gamepad, SilentPadGoesStaleWithin200ms) {
  auto link = std::make_unique<FakeLink>(kF710D, std::vector<Step>{}, kDriveForward);
  FakeLink* raw = link.get();
  Gamepad pad(std::move(link));
  ASSERT_TRUE(test::waitFor([&] { return pad.output().reason == TeleopReason::Moving; }, 1s));
  raw->stopRepeating();
  const auto silent = core::now();
  ASSERT_TRUE(test::waitFor([&] { return pad.output().reason == TeleopReason::ReportsStale; }, 1s));
  const double after = core::toSeconds(core::now() - silent);
  EXPECT_LT(after, 0.3);  // 200 ms rule plus the last in-flight report
  EXPECT_EQ(pad.output().command.v, 0.0);
}

TEST(Gamepad, UnplugStopsAtOnceAndEndsTheThread) {
  auto link = std::make_unique<FakeLink>(kXbox, std::vector<Step>{}, std::nullopt);
  FakeLink* raw = link.get();
  Bytes drive(20, 0);
  drive[1] = 0x14;
  drive[3] = 0x01;  // LB
  drive[9] = 0x7f;  // left stick Y near full up
  drive[8] = 0xff;
  for (int i = 0; i < 5; ++i) raw->push({ReadResult::Status::Ok, drive});
  Gamepad pad(std::move(link));
  ASSERT_TRUE(test::waitFor([&] { return pad.counters().reports == 5; }, 1s));
  EXPECT_EQ(pad.output().reason, TeleopReason::Moving);
  raw->push({ReadResult::Status::NoDevice, {}});
  const auto unplugged = core::now();
  ASSERT_TRUE(test::waitFor([&] { return pad.output().reason == TeleopReason::Disconnected; }, 1s));
  EXPECT_LT(core::toSeconds(core::now() - unplugged), 0.1);  // far inside the 200 ms staleness
  EXPECT_EQ(pad.output().command.v, 0.0);
  EXPECT_TRUE(test::waitFor([&] { return !pad.running(); }, 1s));
  EXPECT_NE(pad.lastProblem().find("NO_DEVICE"), std::string::npos) << pad.lastProblem();
}

TEST(Gamepad, GarbageAndReadErrorsAreCountedAndNeverKeepTheRobotMoving) {
  auto link = std::make_unique<FakeLink>(kF710D, std::vector<Step>{{ReadResult::Status::Ok, kDriveForward}});
  FakeLink* raw = link.get();
  Gamepad pad(std::move(link));
  ASSERT_TRUE(test::waitFor([&] { return pad.output().reason == TeleopReason::Moving; }, 1s));
  const auto start = core::now();
  for (int i = 0; i < 30; ++i) {
    raw->push({ReadResult::Status::Ok, Bytes{0x07, 0x80, 0x00}});  // malformed
    raw->push({ReadResult::Status::Error, {}});
  }
  ASSERT_TRUE(test::waitFor([&] { return pad.output().reason == TeleopReason::ReportsStale; }, 1s));
  EXPECT_LT(core::toSeconds(core::now() - start), 0.3);
  EXPECT_GE(pad.counters().malformed, 1U);
  EXPECT_GE(pad.counters().read_errors, 1U);
  EXPECT_EQ(pad.counters().reports, 1U);
}

TEST(Gamepad, EstopPressReachesTheDaemonSide) {
  auto link = std::make_unique<FakeLink>(
      kF710D, std::vector<Step>{{ReadResult::Status::Ok, kDriveForward}, {ReadResult::Status::Ok, kEstop}}, kEstop);
  Gamepad pad(std::move(link));
  ASSERT_TRUE(test::waitFor([&] { return pad.output().estop_requests == 1; }, 1s));
  EXPECT_EQ(pad.output().reason, TeleopReason::EstopHeld);
  EXPECT_EQ(pad.output().command.v, 0.0);
}

TEST(Gamepad, UnknownModelNamesVendorAndProduct) {
  try {
    Gamepad pad(std::make_unique<FakeLink>(UsbId{0x28de, 0x1142}, std::vector<Step>{}));
    FAIL() << "accepted an unknown gamepad";
  } catch (const UsbError& e) {
    EXPECT_NE(std::string(e.what()).find("28de:1142"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace linenav::usb
