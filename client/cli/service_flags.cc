#include "service_flags.h"

#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <thread>

namespace framegraph::cli {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void OnStopSignal(int /*signal*/) { g_stop.store(true, std::memory_order_relaxed); }

}  // namespace

void ServiceFlags::Add(CLI::App* app, std::string_view timeout_help) {
  app->add_option("--domain", domain, "DDS domain id of the framegraphd service")
      ->capture_default_str()
      ->check(CLI::Range(0, 232));
  app->add_option("--cyclone-config", cyclone_config,
                  "Cyclone DDS XML file (default: CYCLONEDDS_URI if set, else the embedded loopback config)");
  app->add_option("--timeout", timeout_s, std::string(timeout_help))
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
}

void ServiceFlags::AddVia(CLI::App* app) {
  app->add_option("--via", via,
                  "where reads go: auto (the server's shared memory when on this host, else DDS), shm (only "
                  "shared memory; a read it cannot answer is an error), dds (docs/shared-memory.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "shm", "dds"}));
  app->add_option("--shm-instance", shm_instance, "the server's shared_memory.instance")->capture_default_str();
}

std::chrono::nanoseconds ServiceFlags::timeout() const {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(timeout_s * 1e9)));
}

client::ClientOptions ServiceFlags::ClientOptionsFor() const {
  client::ClientOptions options;
  options.domain_id = domain;
  options.cyclone_config = cyclone_config;
  options.default_timeout = std::chrono::duration_cast<std::chrono::milliseconds>(timeout());
  options.via = client::ParseVia(via).value_or(client::Via::kAuto);
  options.shm_instance = shm_instance;
  return options;
}

std::unique_ptr<client::Client> MakeClient(const ServiceFlags& flags, std::string_view command) {
  try {
    return std::make_unique<client::Client>(flags.ClientOptionsFor());
  } catch (const std::exception& e) {
    std::cerr << "framegraph " << command << ": cannot join DDS domain " << flags.domain << ": " << e.what()
              << '\n';
    return nullptr;
  }
}

std::unique_ptr<client::Client> ConnectToServer(const ServiceFlags& flags, std::string_view command) {
  std::unique_ptr<client::Client> client = MakeClient(flags, command);
  if (client == nullptr) return nullptr;
  if (const core::Status s = client->Ping(flags.timeout()); !s) {
    // The client's message says what it found (no server, or a silent one) and the likely causes.
    std::cerr << "framegraph " << command << ": no framegraphd answered on DDS domain " << flags.domain << " within "
              << Fixed(flags.timeout_s, 3) << " s: " << s.error().message << '\n';
    return nullptr;
  }
  return client;
}

void InstallStopHandler() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool StopRequested() { return g_stop.load(std::memory_order_relaxed); }

bool SleepUntil(std::chrono::steady_clock::time_point deadline) {
  constexpr auto kSlice = std::chrono::milliseconds(20);
  while (!StopRequested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return true;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(deadline - now, kSlice));
  }
  return false;
}

core::TimePoint Now() {
  return std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
}

std::string Fixed(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, value);
  std::string text(buffer);
  // "-0.000" → "0.000": a sign on a printed zero only confuses.
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
  return text;
}

std::string StampText(core::TimePoint t) {
  const std::int64_t ns = core::ToNanoseconds(t);
  std::int64_t sec = ns / 1'000'000'000;
  std::int64_t frac = ns % 1'000'000'000;
  if (frac < 0) {
    frac += 1'000'000'000;
    --sec;
  }
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%lld.%09lld", static_cast<long long>(sec), static_cast<long long>(frac));
  return buffer;
}

}  // namespace framegraph::cli
