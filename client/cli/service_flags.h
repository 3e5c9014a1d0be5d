#pragma once

// What every subcommand that talks to framegraphd shares: the --domain/--cyclone-config/--timeout
// flags, connecting a Client with a clear error, Ctrl-C handling, and number formatting.

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

#include "framegraph/client/client.h"
#include "framegraph/core/time.h"

namespace framegraph::cli {

/// Flags of a service subcommand. `--domain N` picks the DDS domain; the Cyclone configuration is
/// --cyclone-config FILE if given, else CYCLONEDDS_URI if set, else the embedded loopback default.
struct ServiceFlags {
  int domain = 0;
  std::string cyclone_config;
  double timeout_s = 2.0;
  /// Where read-only calls go: "auto" (shared memory when a live segment is on this host, else
  /// DDS), "shm" or "dds" (ClientOptions::via). Every subcommand uses auto; AddVia lets one choose.
  std::string via = "auto";
  std::string shm_instance = "default";

  /// Adds --domain, --cyclone-config and --timeout (help text `timeout_help`, default `timeout_s`).
  void Add(CLI::App* app, std::string_view timeout_help);
  /// Adds --via auto|shm|dds and --shm-instance.
  void AddVia(CLI::App* app);
  std::chrono::nanoseconds timeout() const;
  client::ClientOptions ClientOptionsFor() const;
};

/// Creates a Client for `flags`. Returns nullptr after printing "framegraph NAME: ..." on stderr
/// when the DDS participant cannot be created. Does not wait for the server.
std::unique_ptr<client::Client> MakeClient(const ServiceFlags& flags, std::string_view command);

/// MakeClient, then Ping(flags.timeout()); nullptr (with the client's message: the domain, the
/// time waited and the likely causes) if no framegraphd answered.
std::unique_ptr<client::Client> ConnectToServer(const ServiceFlags& flags, std::string_view command);

/// Installs SIGINT/SIGTERM handlers that only set a flag (idempotent). Long-running subcommands
/// poll StopRequested() so that Ctrl-C ends them cleanly: endpoints deleted, exit 0.
void InstallStopHandler();
bool StopRequested();
/// Sleeps until `deadline` or a stop request, whichever is first; false if stopped.
bool SleepUntil(std::chrono::steady_clock::time_point deadline);

/// Wall-clock now as a core::TimePoint (the stamps' clock).
core::TimePoint Now();

/// Fixed-point text with `digits` decimals, never "-0.000".
std::string Fixed(double value, int digits);

/// Seconds as "1765680000.123456789" (nanoseconds zero-padded, unlike tf2_echo).
std::string StampText(core::TimePoint t);

}  // namespace framegraph::cli
