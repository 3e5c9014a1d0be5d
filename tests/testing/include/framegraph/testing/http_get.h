#pragma once

// HTTP for tests of framegraphd's HTTP endpoint: a free loopback port, and GET through civetweb's
// client (the same Debian library the server uses; targets including this link Civetweb::civetweb).

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include <civetweb.h>

namespace framegraph::testing {

/// A loopback TCP port nothing listens on right now: the kernel picks it (bind to port 0), the
/// socket is closed, and the caller hands the number to the server. Another process could take it
/// in between; ephemeral ports are picked at random, so that is rare, and the test then fails
/// with the server's "cannot listen" message rather than passing wrongly. -1 if none.
inline int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  int port = -1;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  ::close(fd);
  return port;
}

struct HttpReply {
  int status = 0;  ///< 0: no answer (connection refused, timeout); `error` says why
  std::string content_type;
  std::string body;
  std::string error;
};

/// GET http://127.0.0.1:port/path (or HEAD), read to the end.
inline HttpReply HttpGet(int port, const std::string& path, const char* method = "GET") {
  static const bool initialised = (mg_init_library(0), true);
  (void)initialised;
  HttpReply reply;
  char error[256] = "";
  mg_connection* conn = mg_download("127.0.0.1", port, 0, error, sizeof error,
                                    "%s %s HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", method,
                                    path.c_str());
  if (conn == nullptr) {
    reply.error = error[0] != '\0' ? error : "no connection";
    return reply;
  }
  if (const mg_response_info* info = mg_get_response_info(conn)) {
    reply.status = info->status_code;
    for (int i = 0; i < info->num_headers; ++i) {
      if (std::string(info->http_headers[i].name) == "Content-Type") reply.content_type = info->http_headers[i].value;
    }
  }
  char buf[16384];
  for (int n; (n = mg_read(conn, buf, sizeof buf)) > 0;) reply.body.append(buf, static_cast<std::size_t>(n));
  mg_close_connection(conn);
  return reply;
}

/// Polls GET `path` until it answers `status` (or `timeout` passes); returns the last reply.
inline HttpReply HttpGetUntil(int port, const std::string& path, int status, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  HttpReply r = HttpGet(port, path);
  while (r.status != status && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    r = HttpGet(port, path);
  }
  return r;
}

}  // namespace framegraph::testing
