// SPDX-License-Identifier: MIT
// Transport errors name the device and the cause; addresses parse as DESIGN.md says.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <functional>
#include <string>

#include "linenav/drivers/pioneer/transport.hpp"

namespace linenav::pioneer {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const TransportError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Transport, MissingSerialDeviceSaysSo) {
  const std::string msg = errorOf([] { (void)openSerial("/dev/ttyUSB_linenav_absent", 9600); });
  EXPECT_NE(msg.find("/dev/ttyUSB_linenav_absent"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no such device"), std::string::npos) << msg;
}

TEST(Transport, NonTerminalIsRefusedAsNotASerialPort) {
  char path[] = "/tmp/linenav_not_a_tty_XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  const std::string msg = errorOf([&] { (void)openSerial(path, 9600); });
  ::unlink(path);
  EXPECT_NE(msg.find("not a serial port"), std::string::npos) << msg;
}

TEST(Transport, PermissionDeniedNamesTheDialoutGroup) {
  char path[] = "/tmp/linenav_no_perm_XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  ::chmod(path, 0);
  // Root opens anything, so the open is tried in a child that dropped to 'nobody'; the
  // message comes back through a pipe.
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(pipefd[0]);
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(2);
    const std::string m = errorOf([&] { (void)openSerial(path, 9600); });
    (void)!::write(pipefd[1], m.data(), m.size());
    ::_exit(0);
  }
  ::close(pipefd[1]);
  std::string msg;
  char buf[256];
  for (ssize_t n; (n = ::read(pipefd[0], buf, sizeof buf)) > 0;) msg.append(buf, static_cast<std::size_t>(n));
  ::close(pipefd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::unlink(path);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child could not drop privileges";
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("permission denied"), std::string::npos) << msg;
  EXPECT_NE(msg.find("dialout"), std::string::npos) << msg;
}

TEST(Transport, UnsupportedBaudIsRefusedWithTheChoices) {
  const std::string msg = errorOf([] { (void)openSerial("/dev/null", 1234); });
  EXPECT_NE(msg.find("baud 1234"), std::string::npos) << msg;
  EXPECT_NE(msg.find("115200"), std::string::npos) << msg;
}

TEST(Transport, TcpAddressesParseAndBadOnesAreNamed) {
  const TcpAddress a = parseTcpAddress("tcp:127.0.0.1:8101");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 8101);
  EXPECT_NE(errorOf([] { (void)parseTcpAddress("tcp:127.0.0.1"); }).find("tcp:HOST:PORT"), std::string::npos);
  EXPECT_NE(errorOf([] { (void)parseTcpAddress("tcp:host:99999"); }).find("99999"), std::string::npos);
  EXPECT_NE(errorOf([] { (void)openTransport("udp:1.2.3.4:5", 9600, std::chrono::seconds(1)); })
                .find("expected a serial device"),
            std::string::npos);
}

TEST(Transport, RefusedTcpConnectionSaysSo) {
  // Port 1 on loopback: nothing listens there in a test environment.
  const std::string msg = errorOf([] { (void)openTcp("127.0.0.1", 1, std::chrono::seconds(1)); });
  EXPECT_NE(msg.find("tcp:127.0.0.1:1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("refused"), std::string::npos) << msg;
}

}  // namespace
}  // namespace linenav::pioneer
