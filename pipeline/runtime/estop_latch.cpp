// Persistent emergency-stop latch; see estop_latch.hpp.
#include "linenav/pipeline/runtime/estop_latch.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace linenav::pipeline {

namespace {

namespace fs = std::filesystem;

void fsyncPath(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path + ": cannot open to fsync: " + std::strerror(errno));
  const int r = ::fsync(fd);
  ::close(fd);
  if (r != 0) throw std::runtime_error(path + ": fsync failed: " + std::strerror(errno));
}

}  // namespace

EstopLatch::EstopLatch(std::string dir) : dir_(std::move(dir)) {
  if (dir_.empty()) return;
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("state.dir = " + dir_ + ": cannot create: " + ec.message());
}

std::string EstopLatch::path() const { return dir_.empty() ? std::string() : (fs::path(dir_) / "estop.json").string(); }

std::optional<LatchRecord> EstopLatch::load() const {
  if (dir_.empty()) return std::nullopt;
  const std::string file = path();
  std::error_code ec;
  if (!fs::exists(file, ec) && !ec) return std::nullopt;
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  try {
    const nlohmann::json j = nlohmann::json::parse(text.str());
    return LatchRecord{j.at("reason").get<std::string>(), j.value("detail", std::string()),
                       j.value("date", std::string())};
  } catch (const std::exception& e) {
    return LatchRecord{"unknown", file + " is unreadable (" + e.what() + "); treated as latched", ""};
  }
}

void EstopLatch::latch(const LatchRecord& record) const {
  if (dir_.empty()) return;
  const std::string file = path();
  const std::string tmp = file + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << nlohmann::json{{"reason", record.reason}, {"detail", record.detail}, {"date", record.date}}.dump() << '\n';
    out.flush();
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  fsyncPath(tmp, O_RDONLY);
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) throw std::runtime_error(file + ": cannot rename into place: " + ec.message());
  fsyncPath(dir_, O_RDONLY | O_DIRECTORY);
}

void EstopLatch::clear() const {
  if (dir_.empty()) return;
  std::error_code ec;
  fs::remove(path(), ec);
  if (ec) throw std::runtime_error(path() + ": cannot remove: " + ec.message());
  fsyncPath(dir_, O_RDONLY | O_DIRECTORY);
}

}  // namespace linenav::pipeline
