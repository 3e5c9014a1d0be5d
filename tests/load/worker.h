#pragma once

// The handshake between framegraph-load and its worker processes (--client-mode processes: this
// binary re-executed with --worker-*, each worker running its clients).
//
//   worker                                   parent
//   creates its clients, waits for the server
//   writes 'R' (ready) on stdout      ──▶    waits for every worker's 'R' (so discovery is over
//                                            before any load starts)
//   reads a phase line on stdin       ◀──    writes "start_ns end_ns max_requests\n" (steady clock)
//   runs the phase, writes its result ──▶    reads the result frame
//   ... more phases ...
//   reads EOF on stdin: exits 0       ◀──    closes the worker's stdin, reaps it
//
// Results travel on the pipe, so nothing is written to shared places such as /tmp. A result frame
// is a little-endian binary record (EncodeResult) with a length prefix; the worker's own stdout
// goes to its stderr once the channel is open, so a stray print cannot corrupt a frame.
#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "checker.h"

namespace framegraph::load {

/// One phase of load: clients run from start_ns (steady clock) until end_ns or max_requests
/// (0: no limit) requests each.
struct Phase {
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  std::int64_t max_requests = 0;
};

/// A result as bytes, and back. Decode refuses anything malformed (wrong magic, truncated,
/// implausible sizes, trailing bytes) with false.
std::string EncodeResult(const ClientResult& r);
bool DecodeResult(std::string_view bytes, ClientResult* out);
/// A phase line, and back ("start end max\n").
std::string EncodePhase(const Phase& p);
std::optional<Phase> DecodePhase(std::string_view line);

/// The parent's side of one worker process. Move-only; destroying it closes the pipes and kills
/// the worker if it is still running (normally Finish has reaped it).
class WorkerProcess {
 public:
  /// Starts `args` (args[0] is the binary) with the channel on its stdin/stdout. Throws
  /// std::runtime_error when it cannot.
  explicit WorkerProcess(const std::vector<std::string>& args);
  ~WorkerProcess();
  WorkerProcess(WorkerProcess&& other) noexcept;
  WorkerProcess& operator=(WorkerProcess&&) = delete;
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// Blocks until the worker says it is ready (its clients found the server). False if it died.
  bool WaitReady();
  bool ready() const { return ready_; }
  /// Starts a phase. False if the worker is gone.
  bool Go(const Phase& phase);
  /// Reads the result of the phase started last. False if the worker died or sent garbage.
  bool Collect(ClientResult* out);
  /// Ends the worker (EOF on its stdin) and reaps it. Returns whether it exited 0.
  bool Finish();

 private:
  pid_t pid_ = -1;
  int to_worker_ = -1;    // its stdin
  int from_worker_ = -1;  // its stdout
  bool ready_ = false;
};

/// The worker's side: the channel on its stdin/stdout.
class WorkerChannel {
 public:
  /// Takes over stdin/stdout; from then on the process's stdout (fd 1) is its stderr.
  WorkerChannel();
  ~WorkerChannel();
  WorkerChannel(const WorkerChannel&) = delete;
  WorkerChannel& operator=(const WorkerChannel&) = delete;

  bool SignalReady();
  /// The next phase; nullopt at EOF (the parent is done) or on a malformed line.
  std::optional<Phase> NextPhase();
  bool SendResult(const ClientResult& r);

 private:
  int in_ = -1;
  int out_ = -1;
};

/// I/O helpers over file descriptors (retrying on EINTR and short transfers).
bool WriteAll(int fd, std::string_view bytes);
bool ReadExactly(int fd, std::size_t n, std::string* out);

}  // namespace framegraph::load
