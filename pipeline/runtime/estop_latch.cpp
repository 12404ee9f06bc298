// SPDX-License-Identifier: MIT
// The emergency-stop latch and the armed marker; see estop_latch.hpp.
#include "linenav/pipeline/runtime/estop_latch.hpp"

#include <nlohmann/json.hpp>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "linenav/core/clock.hpp"
#include "linenav/core/durable_file.hpp"

namespace linenav::pipeline {

namespace fs = std::filesystem;

namespace {

template <std::size_t N>
void copyText(std::array<char, N>& out, std::string_view text) noexcept {
  const std::size_t n = std::min(text.size(), N - 1);
  std::copy_n(text.data(), n, out.data());
  out[n] = '\0';
}

std::string dumpSafe(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string readFile(const std::string& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

EstopLatch::EstopLatch(std::string dir) : dir_(std::move(dir)) {
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (dir_.empty()) return;
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("state.dir = " + dir_ + ": cannot create: " + ec.message());
  const std::string file = path();
  if (!fs::exists(file, ec) && !ec) return;
  LatchRecord r;
  r.trip = 1;
  try {
    const nlohmann::json j = nlohmann::json::parse(readFile(file));
    const std::string name = j.at("reason").get<std::string>();
    r.reason = faultReasonFromString(name).value_or(FaultReason::unknown);
    if (r.reason == FaultReason::none) r.reason = FaultReason::unknown;
    copyText(r.detail, "latched before the daemon started: " + j.value("detail", std::string()));
    copyText(r.date, j.value("date", std::string()));
  } catch (const std::exception& e) {
    r.reason = FaultReason::unknown;
    copyText(r.detail, file + " is unreadable (" + e.what() + "); treated as latched");
  }
  Detail d;
  d.text = r.detail;
  detail_.store(d);
  detail_trip_.store(1, std::memory_order_release);
  record_.store(r);
  recorded_trip_ = 1;
  state_.store((std::uint64_t{1} << 8) | static_cast<std::uint64_t>(r.reason), std::memory_order_release);
}

EstopLatch::~EstopLatch() {
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

std::string EstopLatch::path() const { return dir_.empty() ? std::string() : (fs::path(dir_) / "estop.json").string(); }

bool EstopLatch::trip(FaultReason reason, std::string_view detail) noexcept {
  if (reason == FaultReason::none) reason = FaultReason::unknown;
  std::uint64_t s = state_.load(std::memory_order_acquire);
  std::uint64_t next = 0;
  do {
    if ((s & kReasonMask) != 0) return false;  // tripped already: the first reason stays
    next = (((s >> 8) + 1) << 8) | static_cast<std::uint64_t>(reason);
  } while (!state_.compare_exchange_weak(s, next, std::memory_order_acq_rel, std::memory_order_acquire));
  // Only this thread writes detail_ until release(), which waits for detail_trip_.
  Detail d;
  copyText(d.text, detail);
  detail_.store(d);
  detail_trip_.store(next >> 8, std::memory_order_release);
  if (wake_fd_ >= 0) {
    const std::uint64_t one = 1;
    if (::write(wake_fd_, &one, sizeof one) < 0) {
      // Counter saturated or fd gone: the owner also looks on its own period.
    }
  }
  return true;
}

bool EstopLatch::tripped() const noexcept {
  return (state_.load(std::memory_order_acquire) & kReasonMask) != 0;
}

FaultReason EstopLatch::reason() const noexcept {
  return static_cast<FaultReason>(state_.load(std::memory_order_acquire) & kReasonMask);
}

LatchRecord EstopLatch::current() const noexcept {
  for (;;) {
    const std::uint64_t s = state_.load(std::memory_order_acquire);
    LatchRecord r;
    r.reason = static_cast<FaultReason>(s & kReasonMask);
    if (r.reason == FaultReason::none) return r;
    r.trip = s >> 8;
    const LatchRecord recorded = record_.load();
    if (recorded.trip == r.trip) return recorded;
    if (detail_trip_.load(std::memory_order_acquire) == r.trip) r.detail = detail_.load().text;
    // Released and tripped again while we read: the detail may be the next trip's.
    if (state_.load(std::memory_order_acquire) == s) return r;
  }
}

std::optional<LatchRecord> EstopLatch::record(std::string* persist_error) {
  const std::uint64_t s = state_.load(std::memory_order_acquire);
  const std::uint64_t trip = s >> 8;
  if ((s & kReasonMask) == 0 || trip == recorded_trip_) return std::nullopt;
  if (detail_trip_.load(std::memory_order_acquire) != trip) return std::nullopt;  // being written
  LatchRecord r;
  r.reason = static_cast<FaultReason>(s & kReasonMask);
  r.trip = trip;
  r.detail = detail_.load().text;
  copyText(r.date, core::utcIsoNow());
  record_.store(r);
  recorded_trip_ = trip;
  if (!dir_.empty()) {
    try {
      core::replaceFileDurably<std::runtime_error>(
          path(),
          dumpSafe({{"reason", toString(r.reason)}, {"detail", r.detailText()}, {"date", r.dateText()}}) + '\n');
    } catch (const std::exception& e) {
      if (persist_error != nullptr) *persist_error = e.what();
    }
  }
  return r;
}

bool EstopLatch::release() {
  const std::uint64_t s = state_.load(std::memory_order_acquire);
  if ((s & kReasonMask) == 0) return true;
  // Only a recorded trip is released: none goes unlogged. record() needs its detail whole,
  // so its requester is done writing it.
  if (recorded_trip_ != (s >> 8)) return false;
  if (!dir_.empty()) {
    std::error_code ec;
    fs::remove(path(), ec);
    if (ec) throw std::runtime_error(path() + ": cannot remove: " + ec.message());
    core::syncPathOrThrow<std::runtime_error>(dir_, true);
  }
  // No other thread changes state_ while it holds a reason (trip() needs none), so a store.
  state_.store(s & ~kReasonMask, std::memory_order_release);
  return true;
}

std::string ArmedMarker::path() const {
  return dir_.empty() ? std::string() : (fs::path(dir_) / "armed.json").string();
}

bool ArmedMarker::armed() const {
  std::error_code ec;
  return !dir_.empty() && fs::exists(path(), ec);
}

std::optional<std::string> ArmedMarker::load() const {
  if (!armed()) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(readFile(path()));
    return j.value("motion", std::string("motion")) + " since " + j.value("date", std::string("?"));
  } catch (const std::exception& e) {
    return path() + " unreadable (" + e.what() + ")";
  }
}

void ArmedMarker::arm(const std::string& what) const {
  if (dir_.empty()) return;
  core::replaceFileDurably<std::runtime_error>(
      path(), dumpSafe({{"motion", what}, {"date", core::utcIsoNow()}, {"pid", ::getpid()}}) + '\n');
}

void ArmedMarker::disarm() const {
  if (dir_.empty()) return;
  std::error_code ec;
  if (!fs::remove(path(), ec) && !ec) return;  // was not armed
  if (ec) throw std::runtime_error(path() + ": cannot remove: " + ec.message());
  core::syncPathOrThrow<std::runtime_error>(dir_, true);
}

}  // namespace linenav::pipeline
