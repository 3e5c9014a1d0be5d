#pragma once

// Starts and stops a real framegraphd for a test or a load run: loopback only (the embedded
// default config, unless extra arguments name another), its own domain id, bounded shutdown.
// One implementation for the integration tests, the service benchmark and framegraph-load.
//
// Thread-safety: none; one owner drives it.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace framegraph::testing {

class ServerProcess {
 public:
  /// Starts `framegraphd` (a path) on `domain` with `extra` arguments appended.
  ServerProcess(std::string framegraphd, int domain, std::vector<std::string> extra = {})
      : path_(std::move(framegraphd)), domain_(domain), extra_(std::move(extra)) {
    Start();
  }
#ifdef FRAMEGRAPHD_PATH
  /// The framegraphd of this build (targets that define FRAMEGRAPHD_PATH).
  explicit ServerProcess(int domain, std::vector<std::string> extra = {})
      : ServerProcess(FRAMEGRAPHD_PATH, domain, std::move(extra)) {}
#endif
  ~ServerProcess() { Stop(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  /// (Re)starts the process; pid() is -1 if it could not be started.
  void Start() {
    std::vector<std::string> args = {path_, "--domain", std::to_string(domain_), "--log-level", "warn"};
    args.insert(args.end(), extra_.begin(), extra_.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
  }
  /// SIGKILL, no clean-up: what a crash looks like to clients.
  void Kill() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    Reap(0);
  }
  /// SIGTERM, then SIGKILL after `grace`. Returns the exit status, or -1 if it had to be killed,
  /// died of a signal, or was not running.
  int Stop(std::chrono::milliseconds grace = std::chrono::seconds(5)) {
    if (pid_ <= 0) return -1;
    kill(pid_, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + grace;
    while (!Reap(WNOHANG)) {
      if (std::chrono::steady_clock::now() > deadline) {
        kill(pid_, SIGKILL);
        Reap(0);
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }
  /// Whether the process is alive (an exit seen here is reaped and remembered).
  bool Running() { return pid_ > 0 && !Reap(WNOHANG); }
  pid_t pid() const { return pid_; }

 private:
  /// waitpid with `flags`; true (and pid_ = -1) once the process is reaped.
  bool Reap(int flags) {
    for (;;) {
      const pid_t r = waitpid(pid_, &status_, flags);
      if (r < 0 && errno == EINTR) continue;
      if (r == 0) return false;  // WNOHANG: still running
      pid_ = -1;                 // reaped (or not our child any more: nothing left to wait for)
      return true;
    }
  }

  std::string path_;
  int domain_;
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
  int status_ = 0;
};

}  // namespace framegraph::testing
