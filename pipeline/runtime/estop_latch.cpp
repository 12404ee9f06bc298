// Persistent emergency-stop latch; see estop_latch.hpp.
#include "linenav/pipeline/runtime/estop_latch.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "linenav/core/durable_file.hpp"

namespace linenav::pipeline {

namespace fs = std::filesystem;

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
  core::replaceFileDurably<std::runtime_error>(
      path(),
      nlohmann::json{{"reason", record.reason}, {"detail", record.detail}, {"date", record.date}}.dump() + '\n');
}

void EstopLatch::clear() const {
  if (dir_.empty()) return;
  std::error_code ec;
  fs::remove(path(), ec);
  if (ec) throw std::runtime_error(path() + ": cannot remove: " + ec.message());
  core::syncPathOrThrow<std::runtime_error>(dir_, true);
}

}  // namespace linenav::pipeline
