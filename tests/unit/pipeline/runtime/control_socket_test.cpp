// SPDX-License-Identifier: MIT
// The status socket: requests and replies as JSON lines, several clients, malformed input
// answered with an error (not a dropped connection or a crash), and clear client errors
// when no daemon listens.
#include "linenav/pipeline/runtime/control_socket.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "linenav/pipeline/runtime/status.hpp"

namespace linenav::pipeline {
namespace {

std::string tempSocket(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string(name) + "-" + std::to_string(::getpid()) + ".sock"))
      .string();
}

TEST(ControlSocket, StatusRequestGetsTheSnapshot) {
  const std::string path = tempSocket("ln-status");
  std::atomic<int> estops{0};
  ControlServer server(path, [&](const nlohmann::json& req, const Peer&) -> nlohmann::json {
    if (req["cmd"] == "status") {
      StatusSnapshot s;
      s.mode = RunMode::repeat;
      s.key_P = 3;
      s.estop = estops.load() > 0;
      return {{"ok", true}, {"status", toJson(s)}};
    }
    if (req["cmd"] == "estop") {
      ++estops;
      return {{"ok", true}, {"message", "emergency stop latched"}};
    }
    return {{"ok", false}, {"error", "unknown command"}};
  });
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);

  auto reply = requestOnce(path, {{"cmd", "status"}});
  EXPECT_TRUE(reply["ok"].get<bool>());
  EXPECT_EQ(reply["status"]["mode"], "repeat");
  EXPECT_EQ(reply["status"]["key_P"], 3);
  EXPECT_FALSE(reply["status"]["estop"].get<bool>());

  reply = requestOnce(path, {{"cmd", "estop"}});
  EXPECT_EQ(reply["message"], "emergency stop latched");
  reply = requestOnce(path, {{"cmd", "status"}});
  EXPECT_TRUE(reply["status"]["estop"].get<bool>());
  // The server knows the commands: an unknown one never reaches the handler.
  EXPECT_EQ(requestOnce(path, {{"cmd", "fly"}})["error"],
            "unknown command 'fly' (estop, status, watch, idle, release, repeat, resume, teach)");
  EXPECT_EQ(server.requests(), 4u);
}

TEST(ControlSocket, MalformedLinesGetAnErrorReplyAndTheConnectionSurvives) {
  const std::string path = tempSocket("ln-bad");
  ControlServer server(path, [](const nlohmann::json&, const Peer&) -> nlohmann::json { return {{"ok", true}}; });
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  const std::string lines = "not json\n[1,2]\n{\"cmd\":\"status\"}\n";
  ASSERT_EQ(::write(fd, lines.data(), lines.size()), static_cast<ssize_t>(lines.size()));
  std::string got;
  char buf[4096];
  while (std::count(got.begin(), got.end(), '\n') < 3) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    ASSERT_GT(n, 0);
    got.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  std::istringstream replies(got);
  std::string line;
  std::getline(replies, line);
  auto r1 = nlohmann::json::parse(line);
  EXPECT_FALSE(r1["ok"].get<bool>());
  EXPECT_NE(r1["error"].get<std::string>().find("malformed request"), std::string::npos);
  std::getline(replies, line);
  EXPECT_EQ(nlohmann::json::parse(line)["error"], "a request is a JSON object with a string \"cmd\"");
  std::getline(replies, line);
  EXPECT_TRUE(nlohmann::json::parse(line)["ok"].get<bool>());
}

TEST(ControlSocket, ClientSaysWhenNoDaemonRuns) {
  try {
    (void)requestOnce("/tmp/linenav-nobody-here.sock", {{"cmd", "status"}});
    FAIL() << "expected an error";
  } catch (const SocketError& e) {
    EXPECT_STREQ(e.what(), "linenavd is not running (no socket at /tmp/linenav-nobody-here.sock)");
  }
}

TEST(ControlSocket, StaleSocketFileIsReplacedAtStart) {
  const std::string path = tempSocket("ln-stale");
  {
    ControlServer first(path, [](const nlohmann::json&, const Peer&) -> nlohmann::json { return {{"ok", true}}; });
  }
  // Simulate a crash that left the file behind: bind a socket and close it without unlink.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  ::close(fd);
  try {
    (void)requestOnce(path, {{"cmd", "status"}});
    FAIL() << "expected an error";
  } catch (const SocketError& e) {
    EXPECT_NE(std::string(e.what()).find("stale socket"), std::string::npos) << e.what();
  }
  ControlServer second(path, [](const nlohmann::json&, const Peer&) -> nlohmann::json {
    return {{"ok", true}, {"n", 2}};
  });
  EXPECT_EQ(requestOnce(path, {{"cmd", "status"}})["n"], 2);
}

TEST(StatusText, KeyValueLinesInTheMannerOfChronyc) {
  StatusSnapshot s;
  s.mode = RunMode::repeat;
  s.estop = true;
  s.estop_reason = FaultReason::stage_stall;
  s.estop_detail = "match stage silent for 0.52 s";
  s.stages[static_cast<std::size_t>(Stage::extract)] = {0.012, 0.011, 0.019, 0.025, 100};
  const std::string text = toText(s);
  EXPECT_NE(text.find("Mode                : repeat\n"), std::string::npos) << text;
  EXPECT_NE(text.find("E-stop              : LATCHED: stage_stall (match stage silent for 0.52 s)\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("Latency extract     : last 12.0 ms, p50 11.0 ms, p99 19.0 ms, max 25.0 ms\n"),
            std::string::npos)
      << text;
  const auto j = toJson(s);
  EXPECT_DOUBLE_EQ(j["stages"]["extract"]["p99_s"].get<double>(), 0.019);
  EXPECT_EQ(j["estop_reason"], "stage_stall");
}

// A robot rotating in place through a loss in a turn says so, in the text and the JSON.
TEST(StatusText, ABridgeInProgressIsShownWithTheCountOfBridges) {
  StatusSnapshot s;
  s.mode = RunMode::repeat;
  s.nav_state = core::NavState::navigating;
  s.bridging = true;
  s.bridges = 2;
  s.localization_losses = 1;
  const std::string text = toText(s);
  EXPECT_NE(text.find("Navigation          : navigating (bridging a loss in a turn), localization lost 1 times, 2 bridges\n"),
            std::string::npos)
      << text;
  const StatusSnapshot back = fromJson(toJson(s));
  EXPECT_TRUE(back.bridging);
  EXPECT_EQ(back.bridges, 2);
}

// The route a repeat follows and the map's key images (graph nodes) of I_P, I_N, I_NN; a loss
// while the way is blocked says the robot waits without a latch.
TEST(StatusText, TheRouteItsMapNodesAndALossWhileBlocked) {
  StatusSnapshot s;
  s.mode = RunMode::repeat;
  s.nav_state = core::NavState::lost;
  s.key_images = 5;
  s.key_P = 2;
  s.key_N = 3;
  s.key_NN = 4;
  s.route = "main > arm";
  s.node_P = 2;
  s.node_N = 5;
  s.node_NN = 6;
  s.lost_while_obstructed = true;
  const std::string text = toText(s);
  EXPECT_NE(text.find("Route               : main > arm\n"), std::string::npos) << text;
  EXPECT_NE(text.find("Key images          : 5 (P 2, N 3, NN 4); map nodes P 2, N 5, NN 6\n"), std::string::npos)
      << text;
  EXPECT_NE(text.find("lost (the view may be hidden by the obstacle: waiting, no latch)"), std::string::npos) << text;
  const StatusSnapshot back = fromJson(toJson(s));
  EXPECT_EQ(back.route, "main > arm");
  EXPECT_EQ(back.node_P, 2);
  EXPECT_EQ(back.node_N, 5);
  EXPECT_EQ(back.node_NN, 6);
  EXPECT_TRUE(back.lost_while_obstructed);
  // Idle: neither.
  EXPECT_EQ(toText(StatusSnapshot{}).find("Route"), std::string::npos);
  EXPECT_FALSE(fromJson(toJson(StatusSnapshot{})).lost_while_obstructed);
}

// The obstacle governor's state says why the robot waits, in the text and through the JSON.
TEST(StatusText, TheObstacleGovernorSaysWhyTheRobotWaits) {
  StatusSnapshot s;
  s.mode = RunMode::repeat;
  s.obstacle.present = true;
  s.obstacle.state = core::ObstacleState::blocked;
  s.obstacle.reason = core::BlockReason::obstacle;
  s.obstacle.transducer = 3;
  s.obstacle.nearest_range_m = 0.62;
  s.obstacle.nearest_gap_m = 0.45;
  s.obstacle.blocked_s = 12.5;
  s.obstacle.garbage_readings = 4;
  s.obstacle.blocks = 2;
  s.robot.front_bumpers = 0b00100;
  s.robot.malformed_sonar = 7;
  const std::string text = toText(s);
  EXPECT_NE(
      text.find("Obstacles           : BLOCKED: obstacle for 12.5 s; nearest 0.62 m (sonar 3, free way 0.45 m)\n"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("Robot bumpers       : FRONT pressed\n"), std::string::npos) << text;
  EXPECT_NE(text.find("4 garbage, 7 malformed; 2 stops"), std::string::npos) << text;
  EXPECT_NE(oneLine(s).find("blocked: obstacle"), std::string::npos);
  const StatusSnapshot back = fromJson(toJson(s));
  EXPECT_TRUE(back.obstacle.present);
  EXPECT_EQ(back.obstacle.state, core::ObstacleState::blocked);
  EXPECT_EQ(back.obstacle.reason, core::BlockReason::obstacle);
  EXPECT_EQ(toJson(s)["obstacle"]["state"], "blocked");  // names only in the JSON
  EXPECT_EQ(toJson(s)["obstacle"]["reason"], "obstacle");
  nlohmann::json newer = toJson(s);
  newer["obstacle"]["state"] = "hovering";
  EXPECT_THROW((void)fromJson(newer), std::runtime_error);
  EXPECT_EQ(back.obstacle.transducer, 3);
  EXPECT_DOUBLE_EQ(back.obstacle.nearest_range_m, 0.62);
  EXPECT_DOUBLE_EQ(back.obstacle.blocked_s, 12.5);
  EXPECT_EQ(back.robot.front_bumpers, 0b00100);
  EXPECT_EQ(back.robot.malformed_sonar, 7u);
  // Not repeating: no governor in the snapshot.
  EXPECT_FALSE(fromJson(toJson(StatusSnapshot{})).obstacle.present);
  EXPECT_EQ(toText(StatusSnapshot{}).find("Obstacles"), std::string::npos);
}

// Modes and navigation states are enums in the snapshot and names only in its JSON and
// text; every value goes through JSON and back, and a name this build does not know is
// refused naming the key, not read as some other state.
TEST(StatusJson, ModesAndNavigationStatesTravelByNameAndComeBackAsTheSameValue) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < kRunModeNames.size(); ++i) {
    StatusSnapshot s;
    s.mode = static_cast<RunMode>(i);
    const nlohmann::json j = toJson(s);
    names.push_back(j.at("mode").get<std::string>());
    EXPECT_EQ(fromJson(j).mode, s.mode) << names.back();
    EXPECT_NE(toText(s).find("Mode                : " + names.back() + "\n"), std::string::npos) << toText(s);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"idle", "paused", "teach", "repeat"}));
  names.clear();
  for (std::size_t i = 0; i < core::kNavStateNames.size(); ++i) {
    StatusSnapshot s;
    s.nav_state = static_cast<core::NavState>(i);
    const nlohmann::json j = toJson(s);
    names.push_back(j.at("nav_state").get<std::string>());
    EXPECT_EQ(fromJson(j).nav_state, s.nav_state) << names.back();
  }
  EXPECT_EQ(names, (std::vector<std::string>{"initializing", "navigating", "lost", "end_of_map"}));
  StatusSnapshot none;
  EXPECT_EQ(toJson(none).at("nav_state"), "") << "no navigation outside repeat";
  EXPECT_FALSE(fromJson(toJson(none)).nav_state.has_value());

  // The error reading a status whose `key` is `name`; empty when it was accepted.
  const auto refusal = [&none](const char* key, const char* name) -> std::string {
    nlohmann::json bad = toJson(none);
    bad[key] = name;
    try {
      (void)fromJson(bad);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return {};
  };
  EXPECT_NE(refusal("mode", "docking").find("mode = 'docking'"), std::string::npos) << refusal("mode", "docking");
  EXPECT_NE(refusal("nav_state", "tracking").find("nav_state = 'tracking'"), std::string::npos)
      << refusal("nav_state", "tracking");
}

}  // namespace
}  // namespace linenav::pipeline
