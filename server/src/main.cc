// framegraphd: parses flags, loads the configuration, wires the server, waits for SIGINT/SIGTERM.
// All logic lives in framegraph::server_lib.
#include <csignal>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "framegraph/server/config.h"
#include "framegraph/server/http_server.h"
#include "framegraph/server/server.h"
#include "framegraph/transport/entity.h"

namespace {

spdlog::level::level_enum ToSpdlog(framegraph::config::LogLevel level) {
  using framegraph::config::LogLevel;
  switch (level) {
    case LogLevel::TRACE: return spdlog::level::trace;
    case LogLevel::DEBUG: return spdlog::level::debug;
    case LogLevel::WARN: return spdlog::level::warn;
    case LogLevel::ERROR: return spdlog::level::err;
    case LogLevel::OFF: return spdlog::level::off;
    default: return spdlog::level::info;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"framegraphd: the framegraph transform service over Cyclone DDS"};
  std::string config_path;
  int domain = -1;
  std::string log_level;
  std::string cyclone_config;
  bool no_ros2 = false;
  std::string dispatch;
  std::string http;
  app.add_option("--config", config_path, "JSON configuration (proto/framegraph/config.proto)");
  app.add_option("--domain", domain, "DDS domain id (overrides the config)")->check(CLI::Range(0, 232));
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off (overrides the config)");
  app.add_option("--cyclone-config", cyclone_config, "Cyclone DDS XML file (overrides config and CYCLONEDDS_URI)");
  app.add_flag("--no-ros2", no_ros2, "do not subscribe to ROS 2 rt/tf and rt/tf_static");
  app.add_option("--dispatch", dispatch, "request dispatch: listener (default) or waitset")
      ->check(CLI::IsMember({"listener", "waitset"}));
  app.add_option("--http", http,
                 "serve /metrics, /healthz, /readyz and the status page on PORT (loopback) or IPV4:PORT "
                 "(overrides config http.listen; docs/operations.md)");
  CLI11_PARSE(app, argc, argv);

  // Block the stop signals before any thread exists, so every thread (Cyclone's too) inherits the
  // mask and only sigwait below sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto server_log = std::make_shared<spdlog::logger>("framegraph.server", sink);
  auto transport_log = std::make_shared<spdlog::logger>("framegraph.transport", sink);
  try {
    framegraph::config::ServerConfig cfg;
    if (!config_path.empty()) cfg = framegraph::server::LoadConfigFile(config_path);
    if (domain >= 0) cfg.set_domain_id(static_cast<std::uint32_t>(domain));
    if (!cyclone_config.empty()) cfg.set_cyclone_config_file(cyclone_config);
    if (no_ros2) cfg.set_ros2_interop(false);
    if (!dispatch.empty()) cfg.set_request_dispatch(dispatch);
    if (app.count("--http") > 0) {
      (void)framegraph::server::ParseListenAddress(http, "--http");  // "" would turn HTTP off silently
      cfg.mutable_http()->set_listen(http);
    }
    spdlog::level::level_enum level = ToSpdlog(cfg.log_level());
    if (!log_level.empty()) {
      level = spdlog::level::from_str(log_level);
      if (level == spdlog::level::off && log_level != "off") {
        std::fprintf(stderr, "framegraphd: unknown --log-level '%s'\n", log_level.c_str());
        return 2;
      }
    }
    server_log->set_level(level);
    transport_log->set_level(level);
    framegraph::transport::SetLogger(transport_log);

    framegraph::server::Server server(cfg, {server_log});
    int sig = 0;
    sigwait(&stop_signals, &sig);
    server_log->info("signal {}: shutting down", sig);
    server.Stop();
  } catch (const std::exception& e) {
    server_log->error("{}", e.what());
    std::fprintf(stderr, "framegraphd: %s\n", e.what());
    return 1;
  }
  return 0;
}
