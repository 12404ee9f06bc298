// SPDX-License-Identifier: MIT
// The client side of the live view (view_server.hpp): reads JPEG frames from its MJPEG
// stream over plain HTTP/1.0 with POSIX sockets, every step bounded in time. Part of
// linenav::control_client, so linenavctl saves frames without OpenCV: the daemon sends them
// ready to show, and the client only splits the stream.
#pragma once

#include <string>

#include "linenav/pipeline/runtime/control_client.hpp"

namespace linenav::pipeline {

struct HttpUrl {
  std::string host;  // IPv4 address or a name resolved with getaddrinfo
  int port = 80;
  std::string path = "/";
};
// http://HOST[:PORT][/PATH]; throws SocketError naming what is wrong.
[[nodiscard]] HttpUrl parseHttpUrl(const std::string& url);

class MjpegReader {
 public:
  // Connects, asks for url.path and reads the response's header: throws SocketError saying
  // which step failed (connect, the HTTP status, not a multipart stream) or timed out.
  MjpegReader(const HttpUrl& url, double timeout_s = 5.0);
  ~MjpegReader();
  MjpegReader(const MjpegReader&) = delete;
  MjpegReader& operator=(const MjpegReader&) = delete;

  // The next frame's bytes (a JPEG as the server sent it). Throws SocketError when none came
  // within the timeout, the server closed or a part is malformed.
  [[nodiscard]] std::string next();

 private:
  void fill();             // reads more into buffer_ (bounded by the timeout)
  std::string readLine();  // through "\r\n", without it

  int fd_ = -1;
  double timeout_s_;
  std::string where_;
  std::string boundary_;
  std::string buffer_;
};

// One GET; returns the body when the status is 200 (Content-Length or until the server
// closes). Throws SocketError with the status line otherwise.
[[nodiscard]] std::string httpGet(const HttpUrl& url, double timeout_s = 5.0);

}  // namespace linenav::pipeline
