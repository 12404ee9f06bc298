// SPDX-License-Identifier: MIT
// Run directories of the repeat; see run_log.hpp.
#include "linenav/pipeline/runtime/run_log.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <iomanip>
#include <limits>
#include <regex>
#include <sstream>

#include "linenav/core/durable_file.hpp"
#include "linenav/pipeline/map/map_store.hpp"

namespace linenav::pipeline {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTraceHeader =
    "t_s,frame,skipped,extract_ms,match_ms,latency_ms,state,I_P,I_N,I_NN,switched,decision,lines,n_P_a,n_a_N,"
    "n_a_NN,n_a_N_NN,n_P_a_N,initial_best,initial_matches,ibvs,control_lines,rejected_lines,three_view,two_view_NN,"
    "X_a,X_N,X_NN,J_a,error,e_lat,lateral_lines,omega_law,omega_NN,bridging,v,omega,verdict,sent_ms,truth_x,"
    "truth_y,truth_theta,sent_v,sent_omega,obstacle,obstacle_reason,obstacle_sonar,obstacle_range,obstacle_gap,"
    "end_remaining,end_scale,speed_limit,end_reason\n";
constexpr const char* kOdometryHeader = "t_s,x,y,theta,v,omega\n";

// A nav record is written once its command's fate is known, or this long after it was
// matched (the control stage takes the freshest command: a skipped one has no record).
constexpr auto kVerdictWait = std::chrono::seconds(1);

const char* toString(SendRecord::Verdict v) noexcept {
  switch (v) {
    case SendRecord::Verdict::sent:
      return "sent";
    case SendRecord::Verdict::late:
      return "late";
    case SendRecord::Verdict::latched:
      return "latched";
  }
  return "?";
}

// Times to 0.1 ms and durations to 1 us whatever their size (six significant digits would
// blur a 30-minute run's times to 10 ms); other values with the stream's six digits.
struct Fixed {
  double value;
  int decimals;
};
std::ostream& operator<<(std::ostream& o, Fixed f) {
  const std::ios::fmtflags flags = o.flags();
  const std::streamsize precision = o.precision();
  o << std::fixed << std::setprecision(f.decimals) << f.value;
  o.flags(flags);
  o.precision(precision);
  return o;
}
Fixed secondsOf(core::Duration d) {
  return {core::toSeconds(d), 4};
}
Fixed ms(core::Duration d) {
  return {core::toSeconds(d) * 1e3, 3};
}

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RunLogError(file.string() + ": cannot read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::string mapId(const fs::path& map_dir) {
  const std::string text = readText(map_dir / "map.yaml");
  const std::uint64_t h = map::fnv1a64({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::string runName(std::chrono::system_clock::time_point t) {
  const std::time_t s = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H-%M-%SZ", &tm);
  return buf;
}

bool isRunName(const std::string& name) {
  static const std::regex re(R"(\d{4}-\d{2}-\d{2}T\d{2}-\d{2}-\d{2}Z(-\d+)?)");
  return std::regex_match(name, re);
}

std::vector<fs::path> listRuns(const fs::path& runs_dir) {
  std::vector<fs::path> runs;
  std::error_code ec;
  for (fs::directory_iterator it(runs_dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code type_ec;
    if (it->is_directory(type_ec) && !it->is_symlink(type_ec) && isRunName(it->path().filename().string())) {
      runs.push_back(it->path());
    }
  }
  // By time (the first 20 characters), then by the "-N" of runs started in one second.
  auto key = [](const fs::path& p) {
    const std::string name = p.filename().string();
    return std::make_pair(name.substr(0, 20), name.size() > 21 ? std::stoi(name.substr(21)) : 1);
  };
  std::sort(runs.begin(), runs.end(), [&key](const fs::path& a, const fs::path& b) { return key(a) < key(b); });
  return runs;
}

std::vector<std::string> pruneRuns(const fs::path& runs_dir, int keep) {
  std::vector<std::string> removed;
  const std::vector<fs::path> runs = listRuns(runs_dir);
  const std::size_t keep_n = static_cast<std::size_t>(std::max(0, keep));
  for (std::size_t i = 0; i + keep_n < runs.size(); ++i) {
    std::error_code ec;
    fs::remove_all(runs[i], ec);
    if (ec) throw RunLogError(runs[i].string() + ": cannot remove an old run: " + ec.message());
    removed.push_back(runs[i].filename().string());
  }
  return removed;
}

RunLog::RunLog(RunLogOptions options, RunStart start, OdometrySource odometry, std::shared_ptr<FrameTrace> trace)
    : options_(std::move(options)), start_(std::move(start)), odometry_(std::move(odometry)), trace_(std::move(trace)) {
  if (options_.keep < 1) throw RunLogError("RunLog: keep must be >= 1 (state.runs_kept = 0 means no run log)");
  if (!trace_) trace_ = std::make_shared<FrameTrace>(options_.trace_frames);
  std::error_code ec;
  fs::create_directories(options_.runs_dir, ec);
  if (ec) throw RunLogError(options_.runs_dir.string() + ": cannot create: " + ec.message());
  for (const std::string& name : pruneRuns(options_.runs_dir, options_.keep - 1)) {
    spdlog::info("run log: removed the oldest run {} (state.runs_kept = {})", name, options_.keep);
  }
  const auto wall = std::chrono::system_clock::now();
  const std::string base = runName(wall);
  for (int n = 1;; ++n) {
    dir_ = options_.runs_dir / (n == 1 ? base : base + "-" + std::to_string(n));
    if (fs::create_directory(dir_, ec)) break;
    if (ec) throw RunLogError(dir_.string() + ": cannot create: " + ec.message());
    if (n > 1000) throw RunLogError(dir_.string() + ": too many runs in one second");
  }
  t0_ = core::now();
  started_iso_ = core::utcIsoNow();
  core::replaceFileDurably<RunLogError>(
      dir_ / "config.yaml", start_.config_text.empty() ? "# the built-in defaults (no config file)\n"
                                                       : "# " + start_.config_name + "\n" + start_.config_text);
  writeMeta(false, "");
  trace_csv_.open(dir_ / "trace.csv");
  odometry_csv_.open(dir_ / "odometry.csv");
  if (!trace_csv_ || !odometry_csv_) throw RunLogError(dir_.string() + ": cannot create trace.csv / odometry.csv");
  trace_csv_.precision(6);
  odometry_csv_.precision(6);
  trace_csv_ << kTraceHeader;
  odometry_csv_ << kOdometryHeader;
  trace_csv_.flush();
  odometry_csv_.flush();
  writer_ = std::jthread([this](std::stop_token s) { writerLoop(s); });
}

RunLog::~RunLog() {
  try {
    finish("daemon stopped");
  } catch (const std::exception& e) {
    spdlog::error("run log {}: {}", dir_.string(), e.what());
  }
}

void RunLog::recordLatch(const std::string& reason, const std::string& detail) {
  const std::lock_guard<std::mutex> lock(latch_mutex_);
  latches_.push_back({{"reason", reason},
                      {"detail", detail},
                      {"date", core::utcIsoNow()},
                      {"t_s", core::toSeconds(core::now() - t0_)}});
}

void RunLog::fail(const std::string& what) noexcept {
  if (failed_) return;
  failed_ = true;
  spdlog::error("run log {}: {}; the run goes on without it", dir_.string(), what);
}

void RunLog::writerLoop(std::stop_token stop) {
  std::mutex m;
  std::condition_variable_any cv;
  core::Timestamp next_flush = core::now() + options_.flush_period;
  core::Timestamp next_sample = core::now();
  while (!stop.stop_requested()) {
    const core::Timestamp now = core::now();
    if (now >= next_sample) {
      sampleOdometry();
      next_sample += options_.odometry_period;
      if (next_sample < now) next_sample = now + options_.odometry_period;  // no burst after a stall
    }
    if (now >= next_flush) {
      drain(false);
      writeLatches();
      if (!failed_) {
        trace_csv_.flush();
        odometry_csv_.flush();
        if (!trace_csv_ || !odometry_csv_) fail("write failed (disk full?)");
      }
      next_flush = now + options_.flush_period;
    }
    std::unique_lock<std::mutex> lock(m);
    cv.wait_until(lock, stop, std::min(next_sample, next_flush), [] { return false; });
  }
}

void RunLog::sampleOdometry() {
  if (!odometry_ || failed_) return;
  const std::optional<OdometrySample> s = odometry_();
  if (!s) return;
  odometry_csv_ << secondsOf(s->time - t0_) << ',' << s->pose.x << ',' << s->pose.y << ',' << s->pose.theta << ','
                << s->v << ',' << s->omega << '\n';
  ++odometry_rows_;
}

void RunLog::drain(bool all) {
  if (failed_) return;
  const FrameTrace& t = *trace_;
  const std::size_t n_nav = t.navigated.size();
  const std::size_t n_acq = t.acquired.size();
  const std::size_t n_sent = t.sent.size();
  const core::Timestamp now = core::now();
  for (; nav_done_ < n_nav; ++nav_done_) {
    const NavRecord& r = t.navigated[nav_done_];
    while (sent_pos_ < n_sent && t.sent[sent_pos_].capture < r.capture) ++sent_pos_;
    const bool verdict_known = sent_pos_ < n_sent;  // a record for this frame or a later one
    if (!all && !verdict_known && now - r.matched < kVerdictWait) break;
    while (acq_pos_ < n_acq && t.acquired[acq_pos_].capture < r.capture) ++acq_pos_;
    const AcquireRecord* acq =
        acq_pos_ < n_acq && t.acquired[acq_pos_].capture == r.capture ? &t.acquired[acq_pos_] : nullptr;
    const SendRecord* sent =
        sent_pos_ < n_sent && t.sent[sent_pos_].capture == r.capture ? &t.sent[sent_pos_] : nullptr;
    if (sent == nullptr) {
      ++unsent_;
    } else if (sent->verdict == SendRecord::Verdict::sent) {
      ++sent_;
    } else if (sent->verdict == SendRecord::Verdict::late) {
      ++late_;
    } else {
      ++latched_;
    }
    const NavDiagnostics& d = r.diag;
    if (d.switched) ++switches_;
    std::ostream& o = trace_csv_;
    o << secondsOf(r.capture - t0_) << ',' << d.frame << ',' << r.skipped_before << ','
      << ms(r.extracted - r.extract_start) << ',' << ms(r.matched - r.extracted) << ',' << ms(r.matched - r.capture)
      << ',' << toString(d.state) << ',' << d.I_P << ',' << d.I_N << ',' << d.I_NN << ',' << d.switched << ','
      << map::toString(d.decision) << ',' << d.lines << ',' << d.counts.n_P_a << ',' << d.counts.n_a_N << ','
      << d.counts.n_a_NN << ',' << d.counts.n_a_N_NN << ',' << d.counts.n_P_a_N << ',' << d.initial_best << ','
      << d.initial_matches << ',' << control::toString(d.ibvs) << ',' << d.control_lines << ',' << d.rejected_lines
      << ',' << d.three_view << ',' << d.two_view_NN << ',' << d.X_a << ',' << d.X_N << ',' << d.X_NN << ',' << d.J_a
      << ',' << d.error << ',' << d.e_lat << ',' << d.lateral_lines << ',' << d.omega_law << ',' << d.omega_NN << ','
      << d.bridging << ',' << r.command.v << ',' << r.command.omega << ','
      << (sent != nullptr ? toString(sent->verdict) : "none") << ',';
    if (sent != nullptr) o << ms(sent->done - r.capture);
    o << ',';
    if (acq != nullptr && acq->has_truth)
      o << acq->truth.x << ',' << acq->truth.y << ',' << acq->truth.theta;
    else
      o << ",";
    // What the control stage handed on (after the obstacle governor) and the governor's state.
    o << ',';
    if (sent != nullptr)
      o << sent->command.v << ',' << sent->command.omega;
    else
      o << ',';
    o << ',';
    if (sent != nullptr && sent->governed) {
      const control::ObstacleStatus& g = sent->obstacle;
      o << control::toString(g.state) << ',' << control::toString(g.reason) << ',' << g.transducer << ','
        << g.nearest_range << ',' << g.nearest_gap;
    } else {
      o << (sent != nullptr ? "disabled" : "") << ",,,,";
    }
    // The navigator's end of the route (map/navigator.hpp: the slow zone, the view's scale
    // against the last key image, why it ended).
    o << ',' << d.end_remaining << ',' << d.end_scale << ',' << d.speed_limit << ',' << linenav::toString(d.end_reason);
    o << '\n';
  }
}

void RunLog::writeLatches() {
  nlohmann::json list = nlohmann::json::array();
  {
    const std::lock_guard<std::mutex> lock(latch_mutex_);
    if (latches_.size() == latches_written_) return;
    for (const nlohmann::json& l : latches_) list.push_back(l);
    latches_written_ = latches_.size();
  }
  if (failed_) return;
  try {
    core::replaceFileDurably<RunLogError>(dir_ / "latch.json", list.dump(2) + "\n");
  } catch (const std::exception& e) {
    fail(e.what());
  }
}

void RunLog::writeMeta(bool complete, const std::string& end) {
  const FrameTrace& t = *trace_;
  nlohmann::json j;
  j["format"] = 1;
  j["run"] = dir_.filename().string();
  j["started"] = started_iso_;
  j["complete"] = complete;
  j["map"] = {
      {"dir", start_.map_dir}, {"id", start_.map_id}, {"key_images", start_.key_images}, {"source", start_.map_source}};
  j["camera"] = start_.camera;
  j["robot"] = start_.robot;
  j["config"] = {{"file", "config.yaml"}, {"source", start_.config_name}};
  if (complete) {
    j["ended"] = core::utcIsoNow();
    j["end"] = end;
    j["duration_s"] = core::toSeconds(core::now() - t0_);
    j["frames"] = {{"acquired", t.acquired.size()},
                   {"navigated", t.navigated.size()},
                   {"sent", sent_},
                   {"late", late_},
                   {"latched", latched_},
                   {"not_sent", unsent_},
                   {"trace_capacity", options_.trace_frames},
                   {"trace_overflow",
                    {{"acquired", t.acquired.overflowed()},
                     {"navigated", t.navigated.overflowed()},
                     {"sent", t.sent.overflowed()}}}};
    j["key_switches"] = switches_;
    j["odometry_samples"] = odometry_rows_;
    const std::lock_guard<std::mutex> lock(latch_mutex_);
    j["latches"] = latches_.size();
  }
  core::replaceFileDurably<RunLogError>(dir_ / "run.json", j.dump(2) + "\n");
}

void RunLog::finish(const std::string& end) {
  if (finished_) return;
  finished_ = true;
  writer_.request_stop();
  if (writer_.joinable()) writer_.join();
  drain(true);
  sampleOdometry();
  writeLatches();
  trace_csv_.close();
  odometry_csv_.close();
  if (!failed_) {
    for (const char* f : {"trace.csv", "odometry.csv"}) {
      if (const std::string why = core::syncPath(dir_ / f); !why.empty()) fail(std::string(f) + ": " + why);
    }
  }
  writeMeta(true, end);
  spdlog::info("run log: {} ({} frames, {} key switches{})", dir_.string(), trace_->navigated.size(), switches_,
               latches_written_ > 0 ? ", latched" : "");
}

std::unique_ptr<RunLog> startRunLog(const core::DaemonConfig& config, const std::string& map_dir, const map::Map& map,
                                    const pioneer::Robot& robot, std::shared_ptr<FrameTrace> trace) {
  if (config.state.dir.empty() || config.state.runs_kept == 0) return nullptr;
  try {
    RunLogOptions o;
    o.runs_dir = fs::path(config.state.dir) / "runs";
    o.keep = config.state.runs_kept;
    o.trace_frames = static_cast<std::size_t>(config.state.run_max_frames);
    RunStart s;
    s.map_dir = fs::absolute(map_dir).string();
    s.map_id = mapId(map_dir);
    s.key_images = map.size();
    s.map_source = map.params().source;
    s.camera = config.camera.uri;
    s.robot = config.robot.port;
    s.config_name = config.source_name;
    s.config_text = config.source_text;
    OdometrySource odometry = [&robot]() -> std::optional<OdometrySample> {
      const pioneer::RobotState st = robot.state();
      if (st.sips == 0) return std::nullopt;  // nothing heard from the robot yet
      return OdometrySample{st.sip_time, st.pose, st.v, st.omega};
    };
    auto log = std::make_unique<RunLog>(std::move(o), std::move(s), std::move(odometry), std::move(trace));
    spdlog::info("run log: {}", log->dir().string());
    return log;
  } catch (const std::exception& e) {
    spdlog::error("run log: not kept for this repeat: {}", e.what());
    return nullptr;
  }
}

// ---------------------------------------------------------------------------------------
// Reading back.

bool CsvTable::has(const std::string& column) const {
  return std::find(header.begin(), header.end(), column) != header.end();
}

std::vector<std::string> CsvTable::text(const std::string& column) const {
  const auto it = std::find(header.begin(), header.end(), column);
  if (it == header.end()) throw RunLogError("no column '" + column + "'");
  const std::size_t c = static_cast<std::size_t>(it - header.begin());
  std::vector<std::string> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(r[c]);
  return out;
}

std::vector<double> CsvTable::numbers(const std::string& column) const {
  std::vector<double> out;
  for (const std::string& cell : text(column)) {
    char* end = nullptr;
    errno = 0;
    const double v = cell.empty() ? std::numeric_limits<double>::quiet_NaN() : std::strtod(cell.c_str(), &end);
    out.push_back(!cell.empty() && (end == nullptr || *end != '\0') ? std::numeric_limits<double>::quiet_NaN() : v);
  }
  return out;
}

CsvTable readCsv(const fs::path& file) {
  const std::string text = readText(file);
  CsvTable t;
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = line.find(',', start);
      cells.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return cells;
  };
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    ++line_no;
    if (nl == std::string::npos) {  // no newline: the writer died mid-line
      if (!t.header.empty()) t.truncated_last_row = true;
      break;
    }
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (t.header.empty()) {
      t.header = split(line);
      continue;
    }
    std::vector<std::string> cells = split(line);
    if (cells.size() != t.header.size()) {
      throw RunLogError(file.string() + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                        " cells, the header has " + std::to_string(t.header.size()));
    }
    t.rows.push_back(std::move(cells));
  }
  if (t.header.empty()) throw RunLogError(file.string() + ": empty (no header line)");
  return t;
}

RunData readRun(const fs::path& dir) {
  RunData r;
  r.dir = dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw RunLogError(dir.string() + ": not a run directory");
  const fs::path meta = dir / "run.json";
  if (!fs::exists(meta, ec)) throw RunLogError(meta.string() + ": missing (not a run directory of linenavd)");
  try {
    r.meta = nlohmann::json::parse(readText(meta));
  } catch (const nlohmann::json::exception& e) {
    throw RunLogError(meta.string() + ": " + e.what());
  }
  if (!r.meta.is_object() || r.meta.value("format", 0) != 1) {
    throw RunLogError(meta.string() + ": format must be 1");
  }
  r.trace = readCsv(dir / "trace.csv");
  for (const char* c : {"t_s", "state", "I_N", "n_a_N", "n_a_N_NN", "v", "omega", "verdict"}) {
    if (!r.trace.has(c)) throw RunLogError((dir / "trace.csv").string() + ": no column '" + c + "'");
  }
  if (fs::exists(dir / "odometry.csv", ec)) r.odometry = readCsv(dir / "odometry.csv");
  r.latches = nlohmann::json::array();
  if (fs::exists(dir / "latch.json", ec)) {
    try {
      r.latches = nlohmann::json::parse(readText(dir / "latch.json"));
    } catch (const nlohmann::json::exception& e) {
      throw RunLogError((dir / "latch.json").string() + ": " + e.what());
    }
  }
  return r;
}

}  // namespace linenav::pipeline
