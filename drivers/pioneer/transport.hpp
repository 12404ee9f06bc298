// SPDX-License-Identifier: MIT
// Byte transports for ARCOS: they move bytes and report failures, nothing else (the codec
// does the protocol). Serial (termios, raw 8N1, exclusive), TCP (simulators on 8101) and
// the controller's end of a pseudo-terminal (the simulated Pioneer).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

#include "linenav/core/clock.hpp"

namespace linenav::pioneer {

// Opening or using a transport failed; the message names the device and the cause.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class IoStatus : std::uint8_t { kOk, kTimeout, kClosed, kError };

struct IoResult {
  IoStatus status = IoStatus::kOk;
  std::size_t bytes = 0;
  int error = 0;  // errno for kError
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Waits up to `timeout` for bytes and returns what arrived (at least one byte on kOk).
  [[nodiscard]] virtual IoResult read(std::span<std::uint8_t> buffer, core::Duration timeout) noexcept = 0;
  // Writes all bytes, waiting up to `timeout` for room.
  [[nodiscard]] virtual IoResult write(std::span<const std::uint8_t> bytes, core::Duration timeout) noexcept = 0;
  // Discards bytes received but not read yet.
  virtual void discardInput() noexcept = 0;
  [[nodiscard]] virtual const std::string& address() const noexcept = 0;
};

// A transport over one file descriptor (serial line, socket, pty), closed on destruction.
class FdTransport : public Transport {
 public:
  // exclusive: the fd holds TIOCEXCL, released before closing so the line can be reopened.
  FdTransport(int fd, std::string address, bool exclusive = false) noexcept;
  ~FdTransport() override;
  FdTransport(const FdTransport&) = delete;
  FdTransport& operator=(const FdTransport&) = delete;

  [[nodiscard]] IoResult read(std::span<std::uint8_t> buffer, core::Duration timeout) noexcept override;
  [[nodiscard]] IoResult write(std::span<const std::uint8_t> bytes, core::Duration timeout) noexcept override;
  void discardInput() noexcept override;
  [[nodiscard]] const std::string& address() const noexcept override { return address_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  int fd_;
  std::string address_;
  bool exclusive_;
};

// Opens a serial device: raw 8N1, no flow control, the given baud, exclusive (TIOCEXCL).
// Throws TransportError naming the device: missing, permission denied (dialout group),
// busy, not a terminal, unsupported baud.
[[nodiscard]] std::unique_ptr<Transport> openSerial(const std::string& device, int baud);

// Connects to host:port within `timeout`. Throws TransportError (unknown host, refused,
// timed out).
[[nodiscard]] std::unique_ptr<Transport> openTcp(const std::string& host, int port, core::Duration timeout);

// Opens an address as DESIGN.md names robots: "/dev/..." (or any path) -> serial,
// "tcp:HOST:PORT" -> TCP. Throws TransportError for a malformed address.
[[nodiscard]] std::unique_ptr<Transport> openTransport(const std::string& address, int baud,
                                                       core::Duration connect_timeout);

// "tcp:HOST:PORT" split; throws TransportError on a malformed address.
struct TcpAddress {
  std::string host;
  int port = 0;
};
[[nodiscard]] TcpAddress parseTcpAddress(const std::string& address);

}  // namespace linenav::pioneer
