#include "framegraph/server/http_server.h"

#include <arpa/inet.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <civetweb.h>

#include "framegraph/core/str_cat.h"

namespace framegraph::server {
namespace {

// StrCat, not "'" + std::string: g++ 12 at -O3 misreports that under -Wrestrict (core/str_cat.h).
std::string Quoted(std::string_view s) { return core::StrCat("'", s, "'"); }

std::uint16_t ParsePort(std::string_view text, std::string_view whole, std::string_view what) {
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < 1 || value > 65535) {
    throw std::invalid_argument(std::string(what) + " " + Quoted(whole) + ": the port must be a number in 1-65535");
  }
  return static_cast<std::uint16_t>(value);
}

}  // namespace

ListenAddress ParseListenAddress(std::string_view text, std::string_view what) {
  const std::string w(what);
  if (text.empty()) throw std::invalid_argument(w + " is empty: give PORT (loopback) or IPV4:PORT");
  if (text.front() == '[' || text.find(':') != text.rfind(':')) {
    throw std::invalid_argument(w + " " + Quoted(text) +
                                ": IPv6 is not available (Debian's civetweb is built without it); give an IPv4 "
                                "address, e.g. 127.0.0.1:9464");
  }
  ListenAddress address;
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) {
    address.port = ParsePort(text, text, what);  // a port alone: loopback
    return address;
  }
  const std::string_view host = text.substr(0, colon);
  if (host.empty()) {
    throw std::invalid_argument(w + " " + Quoted(text) +
                                ": give the address to listen on: 127.0.0.1" + std::string(text) +
                                " (loopback only) or 0.0.0.0" + std::string(text) + " (every interface)");
  }
  in_addr parsed{};
  if (inet_pton(AF_INET, std::string(host).c_str(), &parsed) != 1) {
    throw std::invalid_argument(w + " " + Quoted(text) + ": " + Quoted(host) +
                                " is not a numeric IPv4 address (host names are not resolved; e.g. 127.0.0.1)");
  }
  address.host = std::string(host);
  address.port = ParsePort(text.substr(colon + 1), text, what);
  return address;
}

HttpServer::HttpServer(Options options, std::map<std::string, Handler> routes, std::shared_ptr<spdlog::logger> log)
    : options_(std::move(options)), routes_(std::move(routes)), log_(std::move(log)) {
  // civetweb's global state, once per process (mg_exit_library is never called: the process
  // keeps it until it exits).
  static std::once_flag library_once;
  std::call_once(library_once, [] { mg_init_library(0); });

  const std::string ports = options_.address.ToString();
  const std::string threads = std::to_string(options_.threads);
  const std::string timeout = std::to_string(options_.request_timeout_ms);
  // No document_root: civetweb serves no files and runs no CGI; every path goes to OnRequest.
  const char* config[] = {"listening_ports",    ports.c_str(),   "num_threads",           threads.c_str(),
                          "request_timeout_ms", timeout.c_str(), "enable_keep_alive",     "no",
                          "enable_auth_domain_check", "no",      nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = &HttpServer::OnLog;
  mg_init_data init{};
  init.callbacks = &callbacks;
  init.user_data = this;
  init.configuration_options = config;
  char error_text[256] = "";
  unsigned error_code = 0;
  mg_error_data error{};
  error.code = &error_code;
  error.text = error_text;
  error.text_buffer_size = sizeof error_text;
  context_ = mg_start2(&init, &error);
  if (context_ == nullptr) {
    throw std::runtime_error("http: cannot listen on " + ports + ": " +
                             (error_text[0] != '\0' ? std::string(error_text) : "civetweb failed to start"));
  }
  mg_set_request_handler(context_, "/", &HttpServer::OnRequest, this);
}

HttpServer::~HttpServer() {
  if (context_ == nullptr) return;
  // mg_stop waits for civetweb's threads, so no handler outlives this object. Its master thread
  // polls the listening socket in 2 s slices (civetweb's SOCKET_TIMEOUT_QUANTUM) and sees the stop
  // only between them, which made every shutdown 2 s longer: a connection of civetweb's own client
  // wakes it at once. (Repeated, since the first may arrive before mg_stop has raised its flag.)
  std::atomic<bool> stopped{false};
  std::thread stopper([this, &stopped] {
    mg_stop(context_);
    stopped.store(true);
  });
  const std::string host = options_.address.host == "0.0.0.0" ? "127.0.0.1" : options_.address.host;
  while (!stopped.load()) {
    char error[128];
    if (mg_connection* wake = mg_connect_client(host.c_str(), options_.address.port, 0, error, sizeof error)) {
      mg_close_connection(wake);
    }
    for (int i = 0; i < 20 && !stopped.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  stopper.join();
}

int HttpServer::OnRequest(mg_connection* conn, void* self) {
  return static_cast<HttpServer*>(self)->Handle(conn);
}

int HttpServer::OnLog(const mg_connection* conn, const char* message) {
  // civetweb's own complaints (a client that hung up, a malformed request) go to the server's log.
  const mg_context* ctx = conn != nullptr ? mg_get_context(conn) : nullptr;
  auto* self = ctx != nullptr ? static_cast<HttpServer*>(mg_get_user_data(ctx)) : nullptr;
  if (self != nullptr && self->log_) self->log_->debug("http: {}", message);
  return 1;  // handled: civetweb writes nothing to stderr itself
}

int HttpServer::Handle(mg_connection* conn) {
  const mg_request_info* request = mg_get_request_info(conn);
  const std::string_view method = request->request_method != nullptr ? request->request_method : "";
  const std::string path = request->local_uri != nullptr ? request->local_uri : "";
  HttpResponse response;
  if (method != "GET" && method != "HEAD") {
    response = {405, "text/plain; charset=utf-8", "only GET and HEAD are served\n"};
  } else if (auto it = routes_.find(path); it == routes_.end()) {
    response = {404, "text/plain; charset=utf-8", "not found: " + path + "\n"};
  } else {
    try {
      response = it->second();
    } catch (const std::exception& e) {
      log_->error("http: GET {}: {}", path, e.what());
      response = {500, "text/plain; charset=utf-8", "internal error\n"};
    } catch (...) {
      log_->error("http: GET {}: unknown exception", path);
      response = {500, "text/plain; charset=utf-8", "internal error\n"};
    }
  }
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\n"
            "Content-Type: %s\r\n"
            "Content-Length: %zu\r\n"
            "Cache-Control: no-store\r\n"
            "X-Content-Type-Options: nosniff\r\n"
            "%s"
            "Connection: close\r\n\r\n",
            response.status, mg_get_response_code_text(conn, response.status), response.content_type.c_str(),
            response.body.size(), response.status == 405 ? "Allow: GET, HEAD\r\n" : "");
  if (method != "HEAD" && !response.body.empty()) mg_write(conn, response.body.data(), response.body.size());
  return response.status;
}

}  // namespace framegraph::server
