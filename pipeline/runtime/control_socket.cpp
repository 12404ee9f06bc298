// Unix-socket JSON-lines server and client; see control_socket.hpp.
#include "linenav/pipeline/runtime/control_socket.hpp"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <vector>

namespace linenav::pipeline {

namespace {

constexpr std::size_t kMaxLine = 64 * 1024;

sockaddr_un addressOf(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof(addr.sun_path)) {
    throw SocketError("socket path too long (" + std::to_string(path.size()) + " bytes): " + path);
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return addr;
}

std::string errnoText() { return std::strerror(errno); }

bool writeAll(int fd, const std::string& data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::send(fd, data.data() + done, data.size() - done, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN) {
        pollfd p{fd, POLLOUT, 0};
        if (::poll(&p, 1, 1000) <= 0) return false;
        continue;
      }
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

nlohmann::json errorReply(const std::string& what) { return {{"ok", false}, {"error", what}}; }

}  // namespace

ControlServer::ControlServer(std::string path, RequestHandler handler, unsigned mode, const std::string& group_name)
    : path_(std::move(path)), handler_(std::move(handler)) {
  const sockaddr_un addr = addressOf(path_);
  listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) throw SocketError("cannot create a Unix socket: " + errnoText());
  // A socket file left by a crashed daemon would make bind fail; only remove sockets.
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) ::unlink(path_.c_str());
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const std::string why = errnoText();
    ::close(listen_fd_);
    throw SocketError("cannot bind status socket " + path_ + ": " + why);
  }
  ::chmod(path_.c_str(), mode);
  if (!group_name.empty()) {
    if (const struct group* g = ::getgrnam(group_name.c_str())) {
      if (::chown(path_.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0) {
        // Not fatal: the socket still works for its owner.
      }
    }
  }
  if (::listen(listen_fd_, 16) != 0) {
    const std::string why = errnoText();
    ::close(listen_fd_);
    throw SocketError("cannot listen on " + path_ + ": " + why);
  }
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  thread_ = std::jthread([this](std::stop_token stop) { run(stop); });
}

ControlServer::~ControlServer() {
  thread_.request_stop();
  const std::uint64_t one = 1;
  if (::write(wake_fd_, &one, sizeof(one)) < 0) {
    // The thread also wakes on its poll timeout.
  }
  if (thread_.joinable()) thread_.join();
  ::close(wake_fd_);
  ::close(listen_fd_);
  ::unlink(path_.c_str());
}

void ControlServer::run(std::stop_token stop) {
  std::map<int, std::string> clients;  // fd -> bytes received but not yet a full line
  std::vector<pollfd> fds;
  while (!stop.stop_requested()) {
    fds.clear();
    fds.push_back({listen_fd_, POLLIN, 0});
    fds.push_back({wake_fd_, POLLIN, 0});
    for (const auto& [fd, buf] : clients) fds.push_back({fd, POLLIN, 0});
    if (::poll(fds.data(), fds.size(), 500) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (fds[0].revents & POLLIN) {
      for (;;) {
        const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
        if (fd < 0) break;
        clients.emplace(fd, std::string());
      }
    }
    for (std::size_t i = 2; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      const int fd = fds[i].fd;
      std::string& buf = clients[fd];
      char chunk[4096];
      const ssize_t n = ::recv(fd, chunk, sizeof(chunk), 0);
      bool close_it = n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR);
      if (n > 0) buf.append(chunk, static_cast<std::size_t>(n));
      std::size_t newline;
      while (!close_it && (newline = buf.find('\n')) != std::string::npos) {
        const std::string line = buf.substr(0, newline);
        buf.erase(0, newline + 1);
        nlohmann::json reply;
        try {
          const nlohmann::json request = nlohmann::json::parse(line);
          if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
            reply = errorReply("a request is a JSON object with a string \"cmd\"");
          } else {
            reply = handler_(request);
          }
        } catch (const nlohmann::json::exception& e) {
          reply = errorReply(std::string("malformed request: ") + e.what());
        } catch (const std::exception& e) {
          reply = errorReply(e.what());
        }
        requests_.fetch_add(1, std::memory_order_relaxed);
        if (!writeAll(fd, reply.dump() + "\n")) close_it = true;
      }
      if (buf.size() > kMaxLine) close_it = true;  // a client that never sends a newline
      if (close_it) {
        ::close(fd);
        clients.erase(fd);
      }
    }
  }
  for (const auto& [fd, buf] : clients) ::close(fd);
}

nlohmann::json requestOnce(const std::string& path, const nlohmann::json& request, double timeout_s) {
  const sockaddr_un addr = addressOf(path);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw SocketError("cannot create a Unix socket: " + errnoText());
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == ENOENT) throw SocketError("linenavd is not running (no socket at " + path + ")");
    if (err == ECONNREFUSED) throw SocketError("linenavd is not running (stale socket at " + path + ")");
    if (err == EACCES || err == EPERM) {
      throw SocketError("permission denied on " + path + " (join the linenav group, or run as its owner)");
    }
    throw SocketError("cannot connect to " + path + ": " + std::strerror(err));
  }
  if (!writeAll(fd, request.dump() + "\n")) {
    ::close(fd);
    throw SocketError("linenavd closed " + path + " before the request was sent");
  }
  std::string buf;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (buf.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
    pollfd p{fd, POLLIN, 0};
    if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
      ::close(fd);
      throw SocketError("linenavd did not answer on " + path + " within " + std::to_string(timeout_s) + " s");
    }
    char chunk[4096];
    const ssize_t n = ::recv(fd, chunk, sizeof(chunk), 0);
    if (n <= 0) {
      ::close(fd);
      throw SocketError("linenavd closed " + path + " without answering");
    }
    buf.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return nlohmann::json::parse(buf.substr(0, buf.find('\n')));
}

}  // namespace linenav::pipeline
