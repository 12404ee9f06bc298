// SPDX-License-Identifier: MIT
// The daemon's one emergency-stop latch, and the armed marker: the two records in state.dir
// that make a stop outlive the process.
//
// EstopLatch has one writer and many requesters:
// - trip() is for any thread, the real-time ones included (the watchdog, the control socket,
//   the supervisor): lock-free, no allocation, no I/O. The first reason wins; a trip while
//   tripped changes nothing. Whoever trips also stops the robot itself (Robot::
//   emergencyStop()): the latch records the stop, it does not deliver it.
// - record() and release() belong to one owner thread (the daemon's supervisor). record()
//   writes the trip to STATE_DIR/estop.json durably (temporary file, fsync, rename, fsync of
//   the directory) and publishes it for status; release() removes the file and clears the
//   latch, and only releases a recorded trip. So the record's seqlock has exactly one
//   writer, and the trip's detail another (the requester that won the trip), never two at
//   once: a trip is recorded only once its winner has finished writing its detail.
// - tripped() and reason() are single atomics for every thread; current() is the seqlocked
//   record for status.
// A daemon that starts and finds estop.json starts tripped with the recorded reason; a file
// that cannot be read or parsed counts as tripped (reason `unknown`): any doubt ends in the
// robot stopped.
//
// ArmedMarker: STATE_DIR/armed.json exists exactly while the robot is commanded to move
// (teach, repeat). It is written durably before motion starts and removed on every clean
// stop; a daemon that starts and finds it ended uncleanly with the robot moving, and starts
// latched (reason unclean_restart).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "linenav/core/seqlock.hpp"
#include "linenav/pipeline/runtime/fault.hpp"

namespace linenav::pipeline {

struct LatchRecord {
  FaultReason reason = FaultReason::none;
  std::array<char, 200> detail{};  // one line, NUL-terminated
  std::array<char, 32> date{};     // ISO 8601 UTC when recorded; empty while not recorded yet
  std::uint64_t trip = 0;          // which trip of this process (0: none)

  [[nodiscard]] std::string detailText() const { return detail.data(); }
  [[nodiscard]] std::string dateText() const { return date.data(); }
};

class EstopLatch {
 public:
  // An empty dir keeps the latch in memory only. The directory is created when missing
  // (std::runtime_error naming it when that fails). Loads estop.json: found, the latch
  // starts tripped with its record.
  explicit EstopLatch(std::string dir);
  ~EstopLatch();
  EstopLatch(const EstopLatch&) = delete;
  EstopLatch& operator=(const EstopLatch&) = delete;

  // Any thread. Returns whether this call tripped the latch (false: it was tripped).
  bool trip(FaultReason reason, std::string_view detail) noexcept;
  [[nodiscard]] bool tripped() const noexcept;
  [[nodiscard]] FaultReason reason() const noexcept;
  // Trips so far in this process (a restart loaded from the file counts as one).
  [[nodiscard]] std::uint64_t trips() const noexcept { return state_.load(std::memory_order_acquire) >> 8; }
  // The latch for status: reason none when released; while the owner has not recorded a
  // fresh trip, its reason and detail with an empty date.
  [[nodiscard]] LatchRecord current() const noexcept;

  // Owner thread only. Records a trip not recorded yet and returns it (for its one log line);
  // nullopt when there is nothing new. `persist_error` receives why estop.json could not be
  // written (the latch stays tripped in memory).
  std::optional<LatchRecord> record(std::string* persist_error = nullptr);
  // Owner thread only. Clears the latch and removes estop.json. Returns false when the
  // current trip has not been record()ed yet (record, then call again): no trip is released
  // unrecorded. Throws std::runtime_error naming the file when it cannot be removed (the
  // latch stays).
  bool release();

  // An eventfd that becomes readable on every trip, for the owner's poll(); -1 if none.
  [[nodiscard]] int wakeFd() const noexcept { return wake_fd_; }
  [[nodiscard]] std::string path() const;
  [[nodiscard]] const std::string& dir() const noexcept { return dir_; }

 private:
  struct Detail {
    std::array<char, 200> text{};
  };
  static constexpr std::uint64_t kReasonMask = 0xFF;

  std::string dir_;
  // (trip number << 8) | FaultReason: one word, so "tripped, and why" is never torn.
  std::atomic<std::uint64_t> state_{0};
  core::Seqlock<Detail> detail_;               // written by the requester that won the trip
  std::atomic<std::uint64_t> detail_trip_{0};  // trip whose detail_ is complete
  core::Seqlock<LatchRecord> record_;          // written by the owner
  std::uint64_t recorded_trip_ = 0;            // owner only
  int wake_fd_ = -1;
};

class ArmedMarker {
 public:
  explicit ArmedMarker(std::string dir) : dir_(std::move(dir)) {}
  // What a marker left by an earlier process says ("repeat /var/lib/linenav/maps/hall since
  // 2024-..."), or nothing when there is none.
  [[nodiscard]] std::optional<std::string> load() const;
  // Durably written before motion starts; throws std::runtime_error naming the file.
  void arm(const std::string& what) const;
  // Removed (and the directory fsynced) on a clean stop; throws std::runtime_error.
  void disarm() const;
  [[nodiscard]] bool armed() const;
  [[nodiscard]] std::string path() const;

 private:
  std::string dir_;
};

}  // namespace linenav::pipeline
