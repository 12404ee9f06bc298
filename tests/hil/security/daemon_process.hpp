// SPDX-License-Identifier: MIT
// The real linenavd as a child process on the simulated bench (robot.port = sim:, the
// simulated Pioneer on a pty behind the real ARCOS driver; camera sim:room following it),
// with its control socket, state directory and log in a temporary directory. What the
// simulated robot really does is read from the status JSON's "sim" block (its ground truth,
// measured on the simulator's side of the serial line), and what the daemon process costs
// from /proc.
#pragma once

#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "linenav/pipeline/runtime/control_client.hpp"

namespace linenav::security {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

inline double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
inline double monotonicSeconds() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

inline fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("linenav-sec-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct ProcessRun {
  int code = -1;  // exit status, or 128 + signal
  std::string out;
  std::string err;
  double wall_ms = 0.0;
};

// Runs argv (no shell) to completion, capturing its output. in_child runs after fork in the
// child (e.g. to drop privileges); it must only make async-signal-safe calls.
inline ProcessRun runProgram(const std::vector<std::string>& argv, double timeout_s = 20.0,
                             const std::function<void()>& in_child = {}) {
  int out[2];
  int err[2];
  if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const Clock::time_point t0 = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::dup2(err[1], 2);
    if (in_child) in_child();
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  ::close(out[1]);
  ::close(err[1]);
  ProcessRun r;
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  int open_fds = 2;
  while (open_fds > 0 && secondsSince(t0) < timeout_s) {
    if (::poll(fds, 2, 100) <= 0) continue;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
      if (n > 0) {
        (i == 0 ? r.out : r.err).append(buf, static_cast<std::size_t>(n));
      } else {
        ::close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  if (open_fds > 0) ::kill(pid, SIGKILL);
  for (const pollfd& p : fds) {
    if (p.fd >= 0) ::close(p.fd);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.wall_ms = secondsSince(t0) * 1000.0;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

struct DaemonOptions {
  std::optional<fs::path> state_dir;  // default: inside the daemon's directory
  std::string navigation_map;         // navigation.map
  std::string access;                 // the access: section; default: roots = dir and the map's parent
  std::string extra_status;           // more keys of the status: section, e.g. "max_clients: 64"
  std::optional<rlim_t> nofile;       // RLIMIT_NOFILE of the daemon
  std::string map_root;               // a directory teach and repeat may use
  // The stages pinned and SCHED_FIFO as in conf/linenavd.yaml, the robot port's thread above
  // them (falls back to normal priority where refused): a repeat on a machine busy with other
  // tests then still meets its deadlines.
  bool realtime = false;
};

class DaemonProcess {
 public:
  DaemonProcess(const std::string& name, const DaemonOptions& o = {}) : dir(tempDir(name)) {
    socket = (dir / "ctl.sock").string();
    const fs::path state = o.state_dir ? *o.state_dir : dir / "state";
    std::string roots = dir.string();
    if (!o.map_root.empty()) roots += ":" + o.map_root;
    const std::string access = o.access.empty() ? "{path_roots: \"" + roots + "\"}" : o.access;
    std::ofstream(dir / "linenavd.yaml")
        << "camera: {uri: \"sim:room\", fps: 30}\n"
        << "robot: {port: \"sim:\"" << (o.realtime ? ", io_thread: {cpu: 1, priority: 85}" : "") << "}\n"
        << (o.navigation_map.empty() ? "" : "navigation: {map: \"" + o.navigation_map + "\"}\n")
        << "pipeline: {lock_memory: false"
        << (o.realtime ? ", threads: {acquire: {cpu: 0, priority: 60}, extract: {cpu: 0, priority: 50}, "
                         "match: {cpu: 1, priority: 50}, control: {cpu: 1, priority: 70}, "
                         "watchdog: {cpu: 1, priority: 80}}"
                       : "")
        << "}\n"
        << "status: {socket: \"" << socket << "\"" << (o.extra_status.empty() ? "" : ", " + o.extra_status) << "}\n"
        << "state: {dir: \"" << state.string() << "\"}\n"
        << "access: " << access << "\n"
        << "teach: {driver: path}\n"
        << "log: {sink: console, async: false, level: info}\n";
    start(o.nofile);
  }
  ~DaemonProcess() {
    stop();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  // SIGTERM (a clean stop), then SIGKILL after 10 s.
  void stop() {
    if (pid <= 0) return;
    ::kill(pid, SIGTERM);
    for (int i = 0; i < 200 && alive(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (alive()) ::kill(pid, SIGKILL);
    reap();
  }
  // The crash: SIGKILL, nothing cleaned up.
  void kill9() {
    ::kill(pid, SIGKILL);
    reap();
  }
  [[nodiscard]] bool alive() {
    if (pid <= 0) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      exit_status = status;
      pid = -1;
      return false;
    }
    return true;
  }

  [[nodiscard]] json request(const json& req, double timeout_s = 5.0) const {
    return pipeline::requestOnce(socket, req, timeout_s);
  }
  [[nodiscard]] json status() const {
    const json r = request({{"cmd", "status"}});
    if (!r.contains("status")) throw std::runtime_error("status refused: " + r.dump());
    return r.at("status");
  }
  // linenavctl --socket SOCKET args...
  [[nodiscard]] ProcessRun ctl(const std::vector<std::string>& args, const std::function<void()>& in_child = {}) const {
    std::vector<std::string> argv = {LINENAVCTL, "--socket", socket};
    argv.insert(argv.end(), args.begin(), args.end());
    return runProgram(argv, 20.0, in_child);
  }
  [[nodiscard]] std::string log() const {
    std::ifstream in(dir / "linenavd.log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  [[nodiscard]] double cpuSeconds() const {
    std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::istringstream fields(text.substr(text.rfind(')') + 2));
    std::string f;
    std::vector<std::string> v;
    while (fields >> f) v.push_back(f);
    // Fields 14 and 15 of /proc/PID/stat (utime, stime) are 11 and 12 after the name.
    return (std::stod(v.at(11)) + std::stod(v.at(12))) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }
  [[nodiscard]] long rssKb() const {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
    }
    return -1;
  }
  [[nodiscard]] int fdCount() const {
    int n = 0;
    std::error_code ec;
    for (auto it = fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec);
         !ec && it != fs::directory_iterator(); it.increment(ec)) {
      ++n;
    }
    return n;
  }

  fs::path dir;
  std::string socket;
  pid_t pid = -1;
  int exit_status = 0;

 private:
  void start(std::optional<rlim_t> nofile) {
    const std::string log_path = (dir / "linenavd.log").string();
    const std::string config = (dir / "linenavd.yaml").string();
    pid = ::fork();
    if (pid == 0) {
      const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      if (nofile) {
        const rlimit l{*nofile, *nofile};
        ::setrlimit(RLIMIT_NOFILE, &l);
      }
      ::execl(LINENAVD, LINENAVD, "--config", config.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const Clock::time_point t0 = Clock::now();
    while (secondsSince(t0) < 20.0) {
      if (!alive()) throw std::runtime_error("linenavd exited at start:\n" + log());
      try {
        (void)status();
        return;
      } catch (const std::exception&) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
    throw std::runtime_error("linenavd did not answer within 20 s:\n" + log());
  }
  void reap() {
    if (pid <= 0) return;
    int status = 0;
    ::waitpid(pid, &status, 0);
    exit_status = status;
    pid = -1;
  }
};

// What the simulated robot did over a window, from its ground truth in the status.
struct Stillness {
  int samples = 0;
  double max_v = 0.0;           // |actual v|, m/s
  double max_omega = 0.0;       // |actual omega|, rad/s
  double max_commanded = 0.0;   // |setpoint| received by the simulator (v, or omega)
  double moved_m = 0.0;         // largest distance from the first pose
  double turned_rad = 0.0;      // largest heading change from the first pose
  bool motors_enabled = false;  // ever, over the window
  std::string modes;            // the daemon's modes seen
};

inline Stillness watchRobot(const DaemonProcess& d, double seconds) {
  Stillness s;
  const json first = d.status().at("sim");
  const double x0 = first.at("x").get<double>();
  const double y0 = first.at("y").get<double>();
  const double th0 = first.at("theta").get<double>();
  const Clock::time_point t0 = Clock::now();
  while (secondsSince(t0) < seconds) {
    const json st = d.status();
    const json& sim = st.at("sim");
    ++s.samples;
    s.max_v = std::max(s.max_v, std::abs(sim.at("v").get<double>()));
    s.max_omega = std::max(s.max_omega, std::abs(sim.at("omega").get<double>()));
    s.max_commanded = std::max({s.max_commanded, std::abs(sim.at("commanded_v").get<double>()),
                                std::abs(sim.at("commanded_omega").get<double>())});
    s.moved_m = std::max(s.moved_m, std::hypot(sim.at("x").get<double>() - x0, sim.at("y").get<double>() - y0));
    s.turned_rad = std::max(s.turned_rad, std::abs(sim.at("theta").get<double>() - th0));
    s.motors_enabled = s.motors_enabled || sim.at("motors_enabled").get<bool>();
    const std::string mode = st.at("mode").get<std::string>();
    if (s.modes.find(mode) == std::string::npos) s.modes += (s.modes.empty() ? "" : ",") + mode;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return s;
}

template <typename Pred>
bool waitFor(Pred pred, double timeout_s, int poll_ms = 50) {
  const Clock::time_point t0 = Clock::now();
  while (secondsSince(t0) < timeout_s) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(poll_ms));
  }
  return pred();
}

}  // namespace linenav::security
