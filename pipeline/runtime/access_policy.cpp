// SPDX-License-Identifier: MIT
// The access policy; see access_policy.hpp.
#include "linenav/pipeline/runtime/access_policy.hpp"

#include <grp.h>
#include <pwd.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace linenav::pipeline {

namespace {

namespace fs = std::filesystem;

std::vector<std::string> splitRoots(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ':')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// `inner` lies strictly inside `root` (both resolved).
bool inside(const fs::path& inner, const fs::path& root) {
  const fs::path rel = inner.lexically_relative(root);
  return !rel.empty() && rel != "." && *rel.begin() != "..";
}

}  // namespace

AccessPolicy AccessPolicy::fromConfig(const core::DaemonConfig& config) {
  AccessPolicy a;
  std::vector<std::string> who;
  if (const std::string& user = config.access.operator_user; !user.empty()) {
    if (const struct passwd* pw = ::getpwnam(user.c_str())) {
      a.uid_ = pw->pw_uid;
      who.push_back("uid " + std::to_string(pw->pw_uid) + " (" + user + ")");
    } else if (user.find_first_not_of("0123456789") == std::string::npos && user.size() < 11) {
      a.uid_ = static_cast<uid_t>(std::stoul(user));
      who.push_back("uid " + user);
    } else {
      spdlog::warn("access.operator_user = {}: no such user; it cannot be an operator", user);
    }
  }
  if (config.access.owner_is_operator && (!a.uid_ || *a.uid_ != ::getuid())) {
    // A second uid: the daemon's own user, who could stop or reconfigure it anyway.
    who.push_back("uid " + std::to_string(::getuid()) + " (linenavd's own)");
  }
  if (!config.access.operator_group.empty()) {
    if (const struct group* g = ::getgrnam(config.access.operator_group.c_str())) {
      a.gid_ = g->gr_gid;
      who.push_back("the group " + config.access.operator_group);
    } else {
      spdlog::warn("access.operator_group = {}: no such group; its members cannot be operators",
                   config.access.operator_group);
    }
  }
  a.operators_ = who.empty() ? std::string("an operator (none is configured)") : std::string();
  for (std::size_t i = 0; i < who.size(); ++i) {
    a.operators_ += (i == 0 ? "" : (i + 1 == who.size() ? " or " : ", ")) + who[i];
  }
  a.owner_ = config.access.owner_is_operator;
  std::vector<std::string> roots = splitRoots(config.access.path_roots);
  if (roots.empty() && !config.state.dir.empty()) roots.push_back(config.state.dir);
  for (const std::string& r : roots) {
    std::error_code ec;
    const fs::path resolved = fs::weakly_canonical(fs::absolute(r), ec);
    a.roots_.push_back(ec ? fs::path(r).lexically_normal().string() : resolved.string());
  }
  return a;
}

bool AccessPolicy::isOperator(const Peer& peer) const noexcept {
  if (uid_ && peer.uid == *uid_) return true;
  if (owner_ && peer.uid == ::getuid()) return true;
  return gid_ && peer.inGroup(*gid_);
}

std::string AccessPolicy::confine(const std::string& path, bool must_exist) const {
  const fs::path p(path);
  if (path.empty() || !p.is_absolute()) {
    throw std::runtime_error("'" + path +
                             "' is not an absolute path (linenavctl resolves relative paths against its "
                             "working directory)");
  }
  std::error_code ec;
  fs::path resolved;
  if (must_exist) {
    resolved = fs::canonical(p, ec);
    if (ec) throw std::runtime_error(path + ": " + ec.message());
  } else {
    if (!fs::is_directory(p.parent_path(), ec))
      throw std::runtime_error(p.parent_path().string() + ": no such directory");
    resolved = fs::weakly_canonical(p, ec);
    if (ec) throw std::runtime_error(path + ": " + ec.message());
  }
  for (const std::string& root : roots_) {
    if (inside(resolved, root)) return resolved.string();
  }
  std::string list;
  for (const std::string& root : roots_) list += (list.empty() ? "" : ":") + root;
  throw std::runtime_error(path + (resolved.string() != path ? " (" + resolved.string() + ")" : std::string()) +
                           " is outside the directories teach and repeat may use (access.path_roots: " +
                           (list.empty() ? std::string("none") : list) + ")");
}

ControlServerOptions controlServerOptions(const core::DaemonConfig& config, const AccessPolicy& access) {
  ControlServerOptions o;
  o.mode = static_cast<unsigned>(std::stoul(config.status.socket_mode, nullptr, 8));
  o.max_clients = config.status.max_clients;
  o.idle_timeout_s = config.status.idle_timeout_s;
  o.is_operator = [&access](const Peer& p) { return access.isOperator(p); };
  o.operator_description = access.operators();
  o.inline_commands.insert("view");  // reads counters only: never blocks
  return o;
}

}  // namespace linenav::pipeline
