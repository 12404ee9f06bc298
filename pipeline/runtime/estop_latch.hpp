// The emergency-stop latch that outlives the daemon: a latched stop is written to
// STATE_DIR/estop.json before the daemon reports it latched, and a daemon that starts and
// finds the file starts latched (robot E_STOP, motors off) with the recorded reason. Only
// release() removes it. A file that cannot be read or parsed counts as latched: any doubt
// ends in the robot stopped.
//
// Writes go to a temporary file that is fsynced and renamed over estop.json, then the
// directory is fsynced, so a crash leaves either the old state or the new one. Not for a
// pipeline thread: this is file I/O, done by the daemon's supervisor or control thread.
#pragma once

#include <optional>
#include <string>

namespace linenav::pipeline {

struct LatchRecord {
  std::string reason;  // FaultReason name, e.g. "operator_request"
  std::string detail;  // one line, e.g. "emergency stop requested"
  std::string date;    // ISO 8601 UTC when it latched
};

class EstopLatch {
 public:
  // An empty dir keeps the latch in memory only. The directory is created when missing.
  explicit EstopLatch(std::string dir);

  // What the state directory holds now (nothing = released).
  [[nodiscard]] std::optional<LatchRecord> load() const;
  // Persists a latch; throws std::runtime_error naming the file when it cannot.
  void latch(const LatchRecord& record) const;
  // Removes the latch; throws std::runtime_error naming the file when it cannot.
  void clear() const;

  [[nodiscard]] std::string path() const;

 private:
  std::string dir_;
};

}  // namespace linenav::pipeline
