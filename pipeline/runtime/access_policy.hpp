// SPDX-License-Identifier: MIT
// Who may run the daemon's operator commands, and where teach and repeat may write and read
// (access.* in the config): the policy the control socket's roles and the daemon's path
// checks apply.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/pipeline/runtime/control_socket.hpp"

namespace linenav::pipeline {

class AccessPolicy {
 public:
  static AccessPolicy fromConfig(const core::DaemonConfig& config);
  [[nodiscard]] bool isOperator(const Peer& peer) const noexcept;
  // "uid 0 or the group linenav", for the "permission denied" reply.
  [[nodiscard]] const std::string& operators() const noexcept { return operators_; }
  // The path with symbolic links resolved, when it lies inside one of the roots; else
  // std::runtime_error saying why. A relative path is refused (the client resolves it
  // against its own working directory). must_exist: the path itself must exist (a map);
  // otherwise its parent must (a new recording).
  [[nodiscard]] std::string confine(const std::string& path, bool must_exist) const;
  [[nodiscard]] const std::vector<std::string>& roots() const noexcept { return roots_; }

 private:
  std::optional<uid_t> uid_;
  std::optional<gid_t> gid_;
  bool owner_ = true;
  std::string operators_;
  std::vector<std::string> roots_;  // resolved
};

// The control socket's options from the config (client cap, idle timeout, roles).
[[nodiscard]] ControlServerOptions controlServerOptions(const core::DaemonConfig& config, const AccessPolicy& access);

}  // namespace linenav::pipeline
