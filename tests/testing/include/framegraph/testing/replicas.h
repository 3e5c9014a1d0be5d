#pragma once

// Helpers for tests of several framegraphd replicas on one domain (tests/fault, tests/integration):
// which replica a client talks to, and how to make it talk to a chosen one.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "framegraph/client/client.h"
#include "framegraph/testing/client_options.h"
#include "framegraph/testing/server_process.h"
#include "framegraph/testing/test_domain.h"

namespace framegraph::testing {

/// A pure translation of `x` along x (the tests' transform values).
inline core::RigidTransform Tr(double x) { return core::RigidTransform(core::Rotation(), Eigen::Vector3d(x, 0, 0)); }

/// The GUID prefix (24 hex digits) of the replica that answered a stats call, or "" on failure.
inline std::string AnsweringReplica(client::Client& client, std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
  auto stats = client.Stats(timeout);
  return stats.ok() ? stats->server_id.substr(0, 24) : std::string();
}

/// SIGSTOP, and returns once every thread of the process has stopped (a signal takes effect only
/// when each thread next enters the kernel: without this wait, a running receive thread may still
/// answer the next request). Bounded to 1 s.
inline void StopProcess(pid_t pid) {
  kill(pid, SIGSTOP);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (std::chrono::steady_clock::now() < deadline) {
    bool all = true;
    std::error_code ec;
    for (const auto& task : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
      std::ifstream in(task.path() / "stat");
      std::string line;
      std::getline(in, line);
      const auto close = line.rfind(')');
      if (close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'T' && line[close + 2] != 't') {
        all = false;
      }
    }
    if (all) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

/// Makes every client in `clients` send its calls to `keep`: `other` is stopped (SIGSTOP) while
/// each client makes one call, so a client that preferred `other` fails over to `keep` and sticks
/// with it (a client that preferred `keep` already stays). Returns keep's id ("" on failure).
inline std::string PinTo(const std::vector<client::Client*>& clients, ServerProcess& other) {
  StopProcess(other.pid());
  std::string id;
  bool same = true;
  for (client::Client* c : clients) {
    const std::string answered = AnsweringReplica(*c);
    if (id.empty()) id = answered;
    same = same && !answered.empty() && answered == id;
  }
  kill(other.pid(), SIGCONT);
  return same ? id : std::string();
}

/// CPU time (user + system) of a process so far, from /proc/<pid>/stat, in seconds.
inline double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  std::getline(in, line);
  // The command name (field 2) may hold spaces: count fields after its closing parenthesis.
  const auto close = line.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream rest(line.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

/// Runs `step` every `period` on a thread of its own until Stop() or destruction, e.g. a
/// publisher feeding replicas while a fault test kills them. A step that throws is reported on
/// stderr and the loop goes on: a publisher's hiccup must not end the test.
class Repeating {
 public:
  Repeating(std::chrono::milliseconds period, std::function<void()> step)
      : thread_([this, period, step = std::move(step)] {
          while (running_.load()) {
            try {
              step();
            } catch (const std::exception& e) {
              std::fprintf(stderr, "repeating step: %s\n", e.what());
            }
            std::this_thread::sleep_for(period);
          }
        }) {}
  Repeating(const Repeating&) = delete;
  Repeating& operator=(const Repeating&) = delete;
  ~Repeating() { Stop(); }
  void Stop() {
    running_.store(false);
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> running_{true};  // before thread_: the thread reads it from its first step
  std::thread thread_;
};

}  // namespace framegraph::testing
