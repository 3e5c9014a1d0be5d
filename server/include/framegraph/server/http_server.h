#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include <spdlog/logger.h>

struct mg_context;
struct mg_connection;

namespace framegraph::server {

/// Where the HTTP endpoint listens: a numeric IPv4 address and a port.
struct ListenAddress {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;
  std::string ToString() const { return host + ":" + std::to_string(port); }
};

/// Parses "PORT" (loopback) or "IPV4:PORT" ("0.0.0.0:PORT" for every interface). Refuses, with a
/// message that names `what` and says what would be right: an empty text, ":PORT" (ambiguous:
/// other tools read it as every interface), host names (resolving them at start-up would depend on
/// the resolver), IPv6 (Debian's civetweb is built without it), ports outside 1-65535.
/// Throws std::invalid_argument.
ListenAddress ParseListenAddress(std::string_view text, std::string_view what = "http listen address");

/// What a handler answers.
struct HttpResponse {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

/// A read-only HTTP endpoint over civetweb (Debian's libcivetweb): GET (and HEAD) of exact paths,
/// each answered by a handler; anything else is 404 or 405. No files are served (no document
/// root), so nothing on disk is reachable through it.
///
/// Handlers run on civetweb's worker threads (a small fixed pool), concurrently with each other
/// and with the rest of the server: they must only read thread-safe state, and an exception they
/// throw becomes a 500 (logged), never a crash.
///
/// Construction binds and starts serving, or throws std::runtime_error saying why (e.g. the
/// address is in use). The destructor stops the server and waits for running handlers, so after
/// it returns no handler runs. Non-copyable, non-movable (civetweb holds a pointer to it).
class HttpServer {
 public:
  using Handler = std::function<HttpResponse()>;
  struct Options {
    ListenAddress address;
    int threads = 4;
    int request_timeout_ms = 10000;
  };

  HttpServer(Options options, std::map<std::string, Handler> routes, std::shared_ptr<spdlog::logger> log);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// The port bound (as asked: the port is never 0).
  std::uint16_t port() const { return options_.address.port; }

 private:
  static int OnRequest(mg_connection* conn, void* self);
  static int OnLog(const mg_connection* conn, const char* message);
  int Handle(mg_connection* conn);

  const Options options_;
  const std::map<std::string, Handler> routes_;
  std::shared_ptr<spdlog::logger> log_;
  mg_context* context_ = nullptr;
};

}  // namespace framegraph::server
