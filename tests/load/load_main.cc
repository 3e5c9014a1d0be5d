// framegraph-load: concurrent clients against framegraphd, every reply checked against a known
// analytic trajectory that a background publisher streams into the server.
//
//   framegraph-load [--server spawn|connect] [--domain N] [--clients N] [--client-mode threads|processes]
//                   [--api sync|callback] [--pipeline D]
//                   [--mix lookup|lookup-interp|batch|convert|mixed] [--batch-size B]
//                   [--frames F] [--depth D] [--publish-hz R] [--duration S | --requests K] [--json]
//
// Clients are each their own DDS participant (framegraph::Client). In --client-mode processes
// (the default) each client is a child process (this binary re-executed with --worker-*), which
// gives every client its own Cyclone receive threads as separate programs have; in threads mode
// all clients share one process (and so one Cyclone domain instance and receive thread), as
// components of one container do. --api sync makes blocking calls, one in flight per client;
// --api callback chains callback-style calls from their completions, --pipeline D in flight per
// client; --server-cpus/--client-cpus place the processes on CPUs. docs/performance.md measures
// these client models side by side, with their CPU per request.
//
// Latency is measured per request (send to reply, steady clock) and every raw sample is kept:
// percentiles come from the sorted union of all clients' samples (no averages of averages).
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "framegraph/transport/domain.h"
#include "framegraph/core/requests.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"
#include "cpu_time.h"
#include "trajectory.h"

extern char** environ;

namespace framegraph::load {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using client::Client;
using client::ClientOptions;
using client::MakeSet;

std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}
std::int64_t SystemNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---- options ----------------------------------------------------------------------------------
struct Options {
  std::string server = "spawn";
  int domain = -1;
  std::string cyclone_config;
  int clients = 1;
  std::string client_mode = "processes";
  std::string mix = "lookup";
  int batch_size = 16;
  int frames = 100;
  int depth = 4;
  double publish_hz = 100;
  int publish_batch = 100;
  int publisher_history = 0;  // 0: KEEP_ALL
  bool publisher = true;
  double duration_s = 5;
  std::int64_t requests = 0;
  double rate_hz = 0;
  int timeout_ms = 2000;
  int spin_us = -1;
  std::string api = "sync";
  int pipeline = 1;
  std::string server_cpus;  // "" = no affinity; else a list like "1" or "0-1"
  std::string client_cpus;
  double warmup_s = 1.0;
  bool json = false;
  bool check = false;
  std::uint64_t seed = 1;
  // Worker (child process) only.
  int worker_first = -1;
  int worker_count = 0;
  std::string worker_result;
  std::int64_t t0_ns = 0;
};

// ---- per-client results -----------------------------------------------------------------------
struct Counts {
  std::uint64_t requests = 0;
  std::uint64_t ops = 0;
  std::uint64_t ok = 0;
  std::uint64_t wrong = 0;
  std::uint64_t errors = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t foreign = 0;
  std::uint64_t late = 0;
  std::uint64_t throttled = 0;  // request writes Cyclone throttled, retried by the client
  std::uint64_t connect_failures = 0;
  std::int64_t first_send_ns = 0;
  std::int64_t last_reply_ns = 0;
  void Add(const Counts& o) {
    requests += o.requests;
    ops += o.ops;
    ok += o.ok;
    wrong += o.wrong;
    errors += o.errors;
    timeouts += o.timeouts;
    foreign += o.foreign;
    late += o.late;
    throttled += o.throttled;
    connect_failures += o.connect_failures;
    if (o.first_send_ns != 0 && (first_send_ns == 0 || o.first_send_ns < first_send_ns)) first_send_ns = o.first_send_ns;
    last_reply_ns = std::max(last_reply_ns, o.last_reply_ns);
  }
};

struct ClientResult {
  Counts counts;
  std::vector<std::uint32_t> latency_ns;  // one per request, saturating at ~4.29 s
  std::vector<std::string> samples_of_failures;
};

// ---- the requests and their expected answers --------------------------------------------------
struct Expectation {
  enum Kind { kLatest, kAt, kConvert, kPoint } kind = kLatest;
  int target = -1;
  int source = 0;
  std::int64_t t_ns = 0;
  Eigen::Quaterniond q_expected = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_SQ = Eigen::Vector3d::Zero();
};

constexpr double kTolerance = 1e-6;

class RequestMaker {
 public:
  RequestMaker(const Options& o, const Trajectory& traj, std::uint64_t seed) : o_(o), traj_(traj), rng_(seed) {}

  /// Fills ops/expectations for one request.
  void Make(std::vector<core::ServiceOp>* ops, std::vector<Expectation>* ex) {
    ops->clear();
    ex->clear();
    std::string kind = o_.mix;
    if (kind == "mixed") {
      const int r = Uniform(0, 99);
      kind = r < 40 ? "lookup" : r < 70 ? "lookup-interp" : r < 80 ? "batch" : r < 90 ? "convert" : "point";
    }
    if (kind == "batch") {
      for (int i = 0; i < o_.batch_size; ++i) Add(i % 2 == 0 ? "lookup" : "lookup-interp", ops, ex);
    } else {
      Add(kind, ops, ex);
    }
  }

  int Uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double UniformReal(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

 private:
  void PickPair(Expectation* e) {
    e->source = Uniform(0, traj_.frames() - 1);
    e->target = Uniform(0, 4) == 0 ? -1 : Uniform(0, traj_.frames() - 1);
    if (e->target == e->source) e->target = -1;
  }
  core::TransformQuery Query(const Expectation& e, core::TimePoint t) const {
    return core::TransformQuery{Trajectory::Name(e.target), Trajectory::Name(e.source), t, std::nullopt};
  }
  void Add(const std::string& kind, std::vector<core::ServiceOp>* ops, std::vector<Expectation>* ex) {
    Expectation e;
    if (kind == "lookup") {
      e.kind = Expectation::kLatest;
      PickPair(&e);
      ops->emplace_back(core::Request(core::LookupRequest{Query(e, core::kTimeZero)}));
    } else if (kind == "lookup-interp" || kind == "point") {
      PickPair(&e);
      // Somewhere inside what has surely been published: between 2 s and 0.5 s ago, never
      // before the first sample.
      const std::int64_t now = SystemNs();
      const std::int64_t period = static_cast<std::int64_t>(1e9 / o_.publish_hz);
      const std::int64_t lo = std::max(now - 2'000'000'000, traj_.t0_ns() + period);
      const std::int64_t hi = std::max(lo + 1, now - 500'000'000);
      e.t_ns = lo + static_cast<std::int64_t>(UniformReal(0, 1) * static_cast<double>(hi - lo));
      if (kind == "point") {
        e.kind = Expectation::kPoint;
        e.p_SQ = Eigen::Vector3d(UniformReal(-1, 1), UniformReal(-1, 1), UniformReal(-1, 1));
        ops->emplace_back(core::Request(
            core::TransformPointRequest{Query(e, core::FromNanoseconds(e.t_ns)), Eigen::Vector3d(e.p_SQ)}));
      } else {
        e.kind = Expectation::kAt;
        ops->emplace_back(core::Request(core::LookupRequest{Query(e, core::FromNanoseconds(e.t_ns))}));
      }
    } else {  // convert: roll-pitch-yaw -> quaternion, checked against Eigen's own composition
      e.kind = Expectation::kConvert;
      const double roll = UniformReal(-3, 3), pitch = UniformReal(-1.5, 1.5), yaw = UniformReal(-3, 3);
      e.q_expected = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
      core::ConvertRequest c;
      c.from = core::RpyRep{roll, pitch, yaw, false};
      c.to = core::RotationKind::kQuaternion;
      ops->emplace_back(core::Request(c));
    }
    ex->push_back(e);
  }

  const Options& o_;
  const Trajectory& traj_;
  std::mt19937_64 rng_;
};

enum class Verdict { kOk, kWrong, kError, kTimeout };

std::string Describe(const Expectation& e) {
  return Trajectory::Name(e.target) + " <- " + Trajectory::Name(e.source) + " t=" + std::to_string(e.t_ns);
}

Verdict Check(const Trajectory& traj, std::int64_t period_ns, const Expectation& e, const core::Reply& reply,
              std::string* why) {
  if (const auto* err = std::get_if<core::Error>(&reply)) {
    *why = Describe(e) + ": " + std::string(core::ToString(err->code)) + ": " + err->message;
    return err->code == core::ErrorCode::kTimeout ? Verdict::kTimeout : Verdict::kError;
  }
  switch (e.kind) {
    case Expectation::kLatest:
    case Expectation::kAt: {
      const auto* l = std::get_if<core::LookupReply>(&reply);
      if (l == nullptr) break;
      const std::int64_t s = core::ToNanoseconds(l->transform.stamp);
      if (e.kind == Expectation::kAt && s != e.t_ns) {
        *why = Describe(e) + ": stamp " + std::to_string(s);
        return Verdict::kWrong;
      }
      // Latest: the resolved stamp must be one the publisher used (its grid).
      if (e.kind == Expectation::kLatest && ((s - traj.t0_ns()) % period_ns != 0 || s < traj.t0_ns())) {
        *why = Describe(e) + ": latest stamp " + std::to_string(s) + " is not a published stamp";
        return Verdict::kWrong;
      }
      const double d = Trajectory::Distance(l->transform.X_target_source, traj.Expected(e.target, e.source, s));
      if (!(d <= kTolerance)) {
        *why = Describe(e) + ": off by " + std::to_string(d);
        return Verdict::kWrong;
      }
      return Verdict::kOk;
    }
    case Expectation::kPoint: {
      const auto* p = std::get_if<core::TransformPointReply>(&reply);
      if (p == nullptr) break;
      const auto* v = std::get_if<Eigen::Vector3d>(&p->output);
      if (v == nullptr) break;
      const Eigen::Vector3d expected = traj.Expected(e.target, e.source, e.t_ns) * e.p_SQ;
      if (!((*v - expected).norm() <= kTolerance) || core::ToNanoseconds(p->stamp) != e.t_ns) {
        *why = Describe(e) + ": point off by " + std::to_string((*v - expected).norm());
        return Verdict::kWrong;
      }
      return Verdict::kOk;
    }
    case Expectation::kConvert: {
      const auto* c = std::get_if<core::ConvertReply>(&reply);
      if (c == nullptr) break;
      const auto* q = std::get_if<core::QuaternionRep>(&c->result);
      if (q == nullptr) break;
      const Eigen::Quaterniond got(q->q.w, q->q.x, q->q.y, q->q.z);
      const double d = got.angularDistance(e.q_expected) + std::abs(got.norm() - 1.0);
      if (!(d <= kTolerance)) {
        *why = "convert: off by " + std::to_string(d);
        return Verdict::kWrong;
      }
      return Verdict::kOk;
    }
  }
  *why = Describe(e) + ": unexpected reply type";
  return Verdict::kWrong;
}

// ---- one client -------------------------------------------------------------------------------
ClientOptions MakeClientOptions(const Options& o) {
  ClientOptions c;
  c.domain_id = o.domain;
  c.cyclone_config = o.cyclone_config;
  c.default_timeout = std::chrono::milliseconds(o.timeout_ms);
  if (o.spin_us >= 0) c.spin = std::chrono::microseconds(o.spin_us);
  return c;
}

/// Checks one reply against its request's expectations and counts it by its worst verdict.
void Record(const Trajectory& traj, std::int64_t period_ns, const std::vector<Expectation>& ex,
            const std::vector<core::ServiceResult>& results, std::int64_t t_send, std::int64_t t_reply,
            ClientResult* out) {
  Counts& c = out->counts;
  const std::size_t n_ops = ex.size();
  if (c.first_send_ns == 0 || t_send < c.first_send_ns) c.first_send_ns = t_send;
  c.last_reply_ns = std::max(c.last_reply_ns, t_reply);
  ++c.requests;
  c.ops += n_ops;
  out->latency_ns.push_back(static_cast<std::uint32_t>(std::min<std::int64_t>(t_reply - t_send, UINT32_MAX)));
  Verdict worst = Verdict::kOk;
  std::string why;
  if (results.size() != n_ops) {
    worst = results.size() == 1 && std::holds_alternative<core::Error>(core::AsReply(results[0])) &&
                    std::get<core::Error>(core::AsReply(results[0])).code == core::ErrorCode::kTimeout
                ? Verdict::kTimeout
                : Verdict::kWrong;
    why = "reply holds " + std::to_string(results.size()) + " results for " + std::to_string(n_ops) + " ops";
  } else {
    for (std::size_t i = 0; i < n_ops; ++i) {
      std::string w;
      const Verdict v = Check(traj, period_ns, ex[i], core::AsReply(results[i]), &w);
      if (static_cast<int>(v) > static_cast<int>(worst)) {
        worst = v;
        why = std::move(w);
      }
    }
  }
  // Precedence when ops of one batch disagree: timeout > error > wrong is not meaningful, so
  // count the request once by its worst verdict in the enum's order (wrong < error < timeout).
  switch (worst) {
    case Verdict::kOk: ++c.ok; break;
    case Verdict::kWrong: ++c.wrong; break;
    case Verdict::kError: ++c.errors; break;
    case Verdict::kTimeout: ++c.timeouts; break;
  }
  if (worst != Verdict::kOk && out->samples_of_failures.size() < 5) out->samples_of_failures.push_back(why);
}

/// The client's own counters, at the end of its run.
void RecordClientCounters(const Client& client, ClientResult* out) {
  out->counts.foreign = client.foreign_replies();
  out->counts.late = client.late_replies();
  out->counts.throttled = client.throttled_sends();
}

/// Runs one client from start_ns (steady) until end_ns or `max_requests`, with blocking calls:
/// one request in flight, the calling thread waits for each reply.
void RunClientSync(const Options& o, int index, Client& client, std::int64_t start_ns, std::int64_t end_ns,
                   std::int64_t max_requests, ClientResult* out) {
  const Trajectory traj(o.frames, o.depth, o.t0_ns);
  const auto period_ns = static_cast<std::int64_t>(1e9 / o.publish_hz);
  RequestMaker maker(o, traj, o.seed * 1000003u + static_cast<std::uint64_t>(index));
  std::vector<core::ServiceOp> ops;
  std::vector<Expectation> ex;
  out->latency_ns.reserve(max_requests > 0 ? static_cast<std::size_t>(max_requests) : 1 << 16);
  std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(start_ns)));
  const double interval_ns = o.rate_hz > 0 ? 1e9 / o.rate_hz : 0;
  for (std::int64_t k = 0;; ++k) {
    if (max_requests > 0 && k >= max_requests) break;
    if (interval_ns > 0) {
      const auto at = start_ns + static_cast<std::int64_t>(interval_ns * static_cast<double>(k));
      if (at >= end_ns) break;
      std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(at)));
    }
    const std::int64_t t_send = SteadyNs();
    if (max_requests <= 0 && t_send >= end_ns) break;
    maker.Make(&ops, &ex);
    std::vector<core::ServiceResult> results = client.Call(std::move(ops), std::chrono::milliseconds(o.timeout_ms));
    Record(traj, period_ns, ex, results, t_send, SteadyNs(), out);
    ops.clear();
  }
  RecordClientCounters(client, out);
}

/// The same bounds with callback-style calls: `o.pipeline` requests in flight, each completion
/// (on the client's Cyclone receive thread) checks its reply and sends the next request, the way
/// ddsperf's listener-mode ping does. No thread waits per request.
class CallbackClient {
 public:
  CallbackClient(const Options& o, int index, Client& client, std::int64_t end_ns, std::int64_t max_requests,
                 ClientResult* out)
      : o_(o),
        client_(client),
        traj_(o.frames, o.depth, o.t0_ns),
        period_ns_(static_cast<std::int64_t>(1e9 / o.publish_hz)),
        maker_(o, traj_, o.seed * 1000003u + static_cast<std::uint64_t>(index)),
        end_ns_(end_ns),
        max_requests_(max_requests),
        out_(out) {
    out_->latency_ns.reserve(max_requests > 0 ? static_cast<std::size_t>(max_requests) : 1 << 16);
  }

  /// Starts the pipeline at start_ns and returns when every call has completed (each one ends by
  /// its reply or its timeout, so this is bounded by end_ns plus one timeout).
  void Run(std::int64_t start_ns) {
    std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(start_ns)));
    for (int i = 0; i < o_.pipeline; ++i) {
      std::unique_lock lock(mutex_);
      if (!SendNextLocked(lock)) break;
    }
    std::unique_lock lock(mutex_);
    done_cv_.wait(lock, [this] { return in_flight_ == 0; });
    RecordClientCounters(client_, out_);
  }

 private:
  /// Sends one more request unless the run's bounds are reached; the lock is released around the
  /// send. Returns whether it sent.
  bool SendNextLocked(std::unique_lock<std::mutex>& lock) {
    if (max_requests_ > 0 && sent_ >= max_requests_) return false;
    const std::int64_t t_send = SteadyNs();
    if (max_requests_ <= 0 && t_send >= end_ns_) return false;
    std::vector<core::ServiceOp> ops;
    std::vector<Expectation> ex;
    maker_.Make(&ops, &ex);
    ++sent_;
    ++in_flight_;
    lock.unlock();
    client_.CallAsync(std::move(ops), std::chrono::milliseconds(o_.timeout_ms),
                      [this, ex = std::move(ex), t_send](std::vector<core::ServiceResult> results) {
                        OnDone(ex, results, t_send);
                      });
    lock.lock();
    return true;
  }

  void OnDone(const std::vector<Expectation>& ex, const std::vector<core::ServiceResult>& results,
              std::int64_t t_send) {
    const std::int64_t t_reply = SteadyNs();
    std::unique_lock lock(mutex_);
    Record(traj_, period_ns_, ex, results, t_send, t_reply, out_);
    --in_flight_;
    SendNextLocked(lock);
    if (in_flight_ == 0) done_cv_.notify_all();
  }

  const Options& o_;
  Client& client_;
  const Trajectory traj_;
  const std::int64_t period_ns_;
  std::mutex mutex_;  // completions of one client can run on different threads (reply, timeout)
  std::condition_variable done_cv_;
  RequestMaker maker_;
  const std::int64_t end_ns_;
  const std::int64_t max_requests_;
  ClientResult* out_;
  std::int64_t sent_ = 0;
  int in_flight_ = 0;
};

/// One client, by the --api the run asked for.
void RunClient(const Options& o, int index, Client& client, std::int64_t start_ns, std::int64_t end_ns,
               std::int64_t max_requests, ClientResult* out) {
  if (o.api == "callback") {
    CallbackClient(o, index, client, end_ns, max_requests, out).Run(start_ns);
  } else {
    RunClientSync(o, index, client, start_ns, end_ns, max_requests, out);
  }
}

// ---- result files (worker -> parent) ---------------------------------------------------------
void WriteResult(const std::string& path, const std::vector<ClientResult>& results) {
  std::ofstream f(path, std::ios::binary);
  Counts total;
  std::vector<std::uint32_t> lat;
  std::vector<std::string> why;
  for (const auto& r : results) {
    total.Add(r.counts);
    lat.insert(lat.end(), r.latency_ns.begin(), r.latency_ns.end());
    for (const auto& w : r.samples_of_failures) why.push_back(w);
  }
  f.write(reinterpret_cast<const char*>(&total), sizeof total);
  const std::uint64_t n = lat.size();
  f.write(reinterpret_cast<const char*>(&n), sizeof n);
  f.write(reinterpret_cast<const char*>(lat.data()), static_cast<std::streamsize>(n * sizeof(std::uint32_t)));
  for (const auto& w : why) f << w << '\n';
}

bool ReadResult(const std::string& path, ClientResult* out) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  f.read(reinterpret_cast<char*>(&out->counts), sizeof out->counts);
  std::uint64_t n = 0;
  f.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!f || n > (1ull << 32)) return false;
  out->latency_ns.resize(n);
  f.read(reinterpret_cast<char*>(out->latency_ns.data()), static_cast<std::streamsize>(n * sizeof(std::uint32_t)));
  std::string line;
  while (std::getline(f, line)) out->samples_of_failures.push_back(line);
  return static_cast<bool>(f) || f.eof();
}

// ---- child processes --------------------------------------------------------------------------
struct Child {
  pid_t pid = -1;
  int ready_fd = -1;  // we read 'R' when its clients have found the server
  int go_fd = -1;     // we write "start_ns end_ns max_requests\n"
  std::string result_path;
  bool ready_seen = false;
};

std::string SelfDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string p(buf, static_cast<std::size_t>(n));
  return p.substr(0, p.rfind('/'));
}

pid_t Spawn(const std::vector<std::string>& args, int stdin_fd, int stdout_fd) {
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (stdin_fd >= 0) posix_spawn_file_actions_adddup2(&fa, stdin_fd, 0);
  if (stdout_fd >= 0) posix_spawn_file_actions_adddup2(&fa, stdout_fd, 1);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Children and the spawned server, for the watchdog.
std::mutex g_pids_mutex;
std::vector<pid_t> g_pids;
void Track(pid_t pid) {
  std::lock_guard lock(g_pids_mutex);
  g_pids.push_back(pid);
}
void KillAllTracked() {
  std::lock_guard lock(g_pids_mutex);
  for (pid_t p : g_pids) kill(p, SIGKILL);
}

void StartWatchdog(double seconds) {
  std::thread([seconds] {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    std::fprintf(stderr, "framegraph-load: watchdog: run exceeded %.0f s, killing everything\n", seconds);
    KillAllTracked();
    _exit(124);
  }).detach();
}

// ---- whole-machine CPU ------------------------------------------------------------------------
/// Busy and total jiffies over all CPUs from /proc/stat ("cpu" line). Busy is user + nice +
/// system + irq + softirq; total adds idle, iowait and steal (time the hypervisor gave away).
struct CpuJiffies {
  double busy = 0;
  double total = 0;
};
CpuJiffies ReadCpuJiffies() {
  std::ifstream stat("/proc/stat");
  std::string cpu;
  double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  stat >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal;
  if (!stat || cpu != "cpu") return {};
  return {user + nice + system + irq + softirq, user + nice + system + idle + iowait + irq + softirq + steal};
}

/// How many of the machine's cores were busy (any process) over the middle of the load window,
/// from 10 % into it to 5 % before its end: the cost side of a throughput figure.
class MachineBusySampler {
 public:
  MachineBusySampler(std::int64_t start_ns, std::int64_t end_ns) {
    const std::int64_t span = end_ns - start_ns;
    thread_ = std::thread([this, from = start_ns + span / 10, to = end_ns - span / 20] {
      std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(from)));
      const CpuJiffies a = ReadCpuJiffies();
      std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(to)));
      const CpuJiffies b = ReadCpuJiffies();
      if (b.total > a.total) {
        busy_cores_ = (b.busy - a.busy) / (b.total - a.total) * static_cast<double>(std::thread::hardware_concurrency());
      }
    });
  }
  /// -1 when it could not be measured.
  double Join() {
    thread_.join();
    return busy_cores_;
  }

 private:
  std::thread thread_;
  double busy_cores_ = -1;
};

// ---- server process ---------------------------------------------------------------------------
struct ProcStats {
  double cpu_s = -1;
  long peak_rss_kb = -1;
};

ProcStats ReadProcStats(pid_t pid) {
  ProcStats s;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string content;
  std::getline(stat, content);  // one line
  const auto rp = content.rfind(')');
  if (rp != std::string::npos) {
    std::istringstream in(content.substr(rp + 2));
    std::vector<std::string> f;
    std::string x;
    while (in >> x) f.push_back(x);
    // After the comm field: state is field 3, utime 14, stime 15 (1-based) -> indices 11, 12 here.
    if (f.size() > 12) {
      const double tck = static_cast<double>(sysconf(_SC_CLK_TCK));
      s.cpu_s = (std::stod(f[11]) + std::stod(f[12])) / tck;
    }
  }
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) s.peak_rss_kb = std::stol(line.substr(6));
  }
  return s;
}

// ---- statistics -------------------------------------------------------------------------------
struct Percentiles {
  double p50 = 0, p90 = 0, p99 = 0, p999 = 0, max = 0, mean = 0;
};
Percentiles ComputePercentiles(std::vector<std::uint32_t>& v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    // Nearest rank on the sorted union of every sample.
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
    return static_cast<double>(v[std::min(rank, v.size() - 1)]) / 1000.0;
  };
  p.p50 = at(0.50);
  p.p90 = at(0.90);
  p.p99 = at(0.99);
  p.p999 = at(0.999);
  p.max = static_cast<double>(v.back()) / 1000.0;
  double sum = 0;
  for (auto x : v) sum += static_cast<double>(x);
  p.mean = sum / static_cast<double>(v.size()) / 1000.0;
  return p;
}

// ---- publisher --------------------------------------------------------------------------------
class Publisher {
 public:
  /// Writes framegraph/tf through its own writer on `client`'s participant: RELIABLE and, by
  /// default, KEEP_ALL, so that a server that falls behind flow-controls the publisher instead
  /// of the writer history silently overwriting unacknowledged samples (with tf2_ros's
  /// KEEP_LAST 100, --publisher-history 100, that is what a slow reader sees as loss). Its own
  /// participant: a Client does not hand out its own.
  explicit Publisher(const Options& o)
      : o_(o), participant_(static_cast<dds_domainid_t>(o.domain), o.cyclone_config) {
    topic_ = transport::CreateTopic(participant_.get(), &framegraph_wire_TransformBatch_desc, transport::kTfTopic);
    transport::Qos qos;
    qos.Reliable(DDS_SECS(10)).Volatile();
    if (o.publisher_history > 0) {
      qos.KeepLast(o.publisher_history);
    } else {
      qos.KeepAll();
    }
    writer_ = transport::Entity(dds_create_writer(participant_.get(), topic_.get(), qos.get(), nullptr),
                                "dds_create_writer(tf)");
  }
  ~Publisher() { Stop(); }

  void Start() {
    thread_ = std::thread([this] { Run(); });
  }
  void Stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  bool Matched() const {
    dds_publication_matched_status_t st{};
    return dds_get_publication_matched_status(writer_.get(), &st) >= 0 && st.current_count > 0;
  }
  /// Seconds from the first to the last write.
  double active_s() const { return static_cast<double>(last_ns_.load() - first_ns_.load()) * 1e-9; }
  std::uint64_t sent() const { return sent_.load(); }
  std::uint64_t samples() const { return samples_.load(); }
  std::uint64_t ticks() const { return ticks_.load(); }
  std::uint64_t late_ticks() const { return late_ticks_.load(); }
  std::uint64_t send_errors() const { return send_errors_.load(); }

 private:
  void Run() {
    const Trajectory traj(o_.frames, o_.depth, o_.t0_ns);
    const auto period_ns = static_cast<std::int64_t>(1e9 / o_.publish_hz);
    // The first stamp is t0 itself; tick k is published at its own stamp's wall time.
    std::vector<core::SetRequest> chunk;
    chunk.reserve(static_cast<std::size_t>(o_.publish_batch));
    for (std::int64_t k = 0; !stop_.load(std::memory_order_relaxed); ++k) {
      const std::int64_t stamp = o_.t0_ns + k * period_ns;
      const std::int64_t wait_ns = stamp - SystemNs();
      if (wait_ns > 0) {
        std::this_thread::sleep_for(std::chrono::nanoseconds(wait_ns));
      } else if (wait_ns < -period_ns) {
        late_ticks_.fetch_add(1, std::memory_order_relaxed);
      }
      for (int i = 0; i < o_.frames; ++i) {
        chunk.push_back(MakeSet(Trajectory::Name(traj.Parent(i)), Trajectory::Name(i), core::FromNanoseconds(stamp),
                                traj.Link(i, stamp), false));
        if (static_cast<int>(chunk.size()) == o_.publish_batch || i + 1 == o_.frames) {
          const transport::WireTransformBatch wire("framegraph-load", chunk);
          if (dds_write(writer_.get(), &wire.get()) >= 0) {
            sent_.fetch_add(chunk.size(), std::memory_order_relaxed);
            samples_.fetch_add(1, std::memory_order_relaxed);
          } else {
            send_errors_.fetch_add(chunk.size(), std::memory_order_relaxed);
          }
          const std::int64_t now_ns = SteadyNs();
          if (first_ns_.load(std::memory_order_relaxed) == 0) first_ns_.store(now_ns);
          last_ns_.store(now_ns, std::memory_order_relaxed);
          chunk.clear();
        }
      }
      ticks_.fetch_add(1, std::memory_order_relaxed);
    }
  }

  const Options& o_;
  transport::Participant participant_;
  transport::Entity topic_;
  transport::Entity writer_;
  std::atomic<std::int64_t> first_ns_{0}, last_ns_{0};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> sent_{0}, samples_{0}, ticks_{0}, late_ticks_{0}, send_errors_{0};
  std::thread thread_;
};

// ---- worker main (child process) --------------------------------------------------------------
int WorkerMain(const Options& o) {
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < o.worker_count; ++i) clients.push_back(std::make_unique<Client>(MakeClientOptions(o)));
  std::uint64_t connect_failures = 0;
  for (auto& c : clients) {
    if (!c->WaitForServer(60s)) ++connect_failures;
  }
  if (write(1, "R", 1) != 1) return 1;
  char line[128] = {};
  std::size_t got = 0;
  while (got < sizeof line - 1) {
    const ssize_t n = read(0, line + got, 1);
    if (n <= 0) return 1;
    if (line[got] == '\n') break;
    got += static_cast<std::size_t>(n);
  }
  long long start_ns = 0, end_ns = 0, max_requests = 0;
  if (std::sscanf(line, "%lld %lld %lld", &start_ns, &end_ns, &max_requests) != 3) return 1;
  std::vector<ClientResult> results(clients.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < clients.size(); ++i) {
    threads.emplace_back([&, i] {
      RunClient(o, o.worker_first + static_cast<int>(i), *clients[i], start_ns, end_ns, max_requests, &results[i]);
    });
  }
  for (auto& t : threads) t.join();
  if (!results.empty()) results[0].counts.connect_failures = connect_failures;
  WriteResult(o.worker_result, results);
  return 0;
}

// ---- the run ----------------------------------------------------------------------------------
std::string JsonEscape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      out += ' ';
    } else {
      out += ch;
    }
  }
  return out;
}

/// Parses a CPU list ("1", "0,2", "0-1") into `set`; false, saying why, on bad syntax or a CPU
/// this machine does not have.
bool ParseCpus(const std::string& text, cpu_set_t* set, std::string* why) {
  CPU_ZERO(set);
  const long n_cpus = sysconf(_SC_NPROCESSORS_ONLN);
  std::istringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    int lo = -1, hi = -1;
    char dash = 0;
    std::istringstream p(part);
    if (!(p >> lo)) lo = -1;
    if (p >> dash) {
      if (dash != '-' || !(p >> hi)) lo = -1;
    } else {
      hi = lo;
    }
    std::string rest;
    if (lo < 0 || hi < lo || (p >> rest) || hi >= n_cpus) {
      *why = "bad CPU list \"" + text + "\" (this machine has CPUs 0-" + std::to_string(n_cpus - 1) + ")";
      return false;
    }
    for (int c = lo; c <= hi; ++c) CPU_SET(static_cast<std::size_t>(c), set);
  }
  if (CPU_COUNT(set) == 0) {
    *why = "empty CPU list";
    return false;
  }
  return true;
}

int Main(Options o) {
  if (o.worker_first >= 0) return WorkerMain(o);

  // CPU placement: the spawned server inherits the affinity of the thread that spawns it, and
  // every thread and process this one starts later inherits the client set.
  cpu_set_t original_cpus, server_cpus, client_cpus;
  sched_getaffinity(0, sizeof original_cpus, &original_cpus);
  std::string why;
  if ((!o.server_cpus.empty() && !ParseCpus(o.server_cpus, &server_cpus, &why)) ||
      (!o.client_cpus.empty() && !ParseCpus(o.client_cpus, &client_cpus, &why))) {
    std::fprintf(stderr, "framegraph-load: %s\n", why.c_str());
    return 2;
  }

  const bool spawn = o.server == "spawn";
  if (o.domain < 0) o.domain = spawn ? 150 + static_cast<int>(getpid() % 70) : 0;
  const double bound_s = o.duration_s;
  // Setup (discovery of up to 64 participants on a busy 2-core VM) + run + teardown, generously.
  StartWatchdog(60.0 + 2.0 * bound_s + 0.5 * o.clients + (o.requests > 0 ? 120.0 : 0.0));

  pid_t server_pid = -1;
  if (spawn) {
    std::vector<std::string> args = {SelfDir() + "/framegraphd", "--domain", std::to_string(o.domain), "--log-level",
                                     "warn"};
    if (!o.cyclone_config.empty()) {
      args.push_back("--cyclone-config");
      args.push_back(o.cyclone_config);
    }
    if (!o.server_cpus.empty()) sched_setaffinity(0, sizeof server_cpus, &server_cpus);
    server_pid = Spawn(args, -1, -1);
    sched_setaffinity(0, sizeof original_cpus, &original_cpus);
    if (server_pid <= 0) {
      std::fprintf(stderr, "framegraph-load: cannot start %s\n", args[0].c_str());
      return 2;
    }
    Track(server_pid);
  }
  if (!o.client_cpus.empty() && sched_setaffinity(0, sizeof client_cpus, &client_cpus) != 0) {
    std::fprintf(stderr, "framegraph-load: sched_setaffinity(%s): %s\n", o.client_cpus.c_str(), std::strerror(errno));
    KillAllTracked();
    return 2;
  }

  // Control client: server stats before/after; it also owns the publisher's participant.
  auto control_owner = std::make_unique<Client>(MakeClientOptions(o));
  Client& control = *control_owner;
  // A consumer-style run (one thread client, no publisher) uses its client as the control client
  // too, so that its CPU is that of one participant, as a real consumer's would be.
  const bool reuse_control = !o.publisher && o.client_mode == "threads" && o.clients > 0;
  if (!control.WaitForServer(30s)) {
    std::fprintf(stderr, "framegraph-load: no server on domain %d\n", o.domain);
    KillAllTracked();
    return 2;
  }
  std::uint64_t base_transforms = 0, base_dropped = 0;
  if (auto s = control.Stats(5s)) {
    base_transforms = s->transforms_total;
    base_dropped = s->dropped_samples;
  }

  // Stamps on a grid starting at t0 (a round second, so the numbers read well).
  // Given with --t0-ns when another process publishes (or several runs share one publisher).
  if (o.t0_ns == 0) o.t0_ns = (SystemNs() / 1'000'000'000 + 1) * 1'000'000'000;
  std::unique_ptr<Publisher> publisher;
  if (o.publisher && o.frames > 0) {
    publisher = std::make_unique<Publisher>(o);
    const auto deadline = Clock::now() + 10s;
    while (!publisher->Matched() && Clock::now() < deadline) std::this_thread::sleep_for(1ms);
    publisher->Start();
  }

  // Clients.
  const std::int64_t per_client_requests =
      o.requests > 0 && o.clients > 0 ? std::max<std::int64_t>(1, o.requests / o.clients) : 0;
  std::vector<ClientResult> results;
  std::vector<Child> children;
  std::vector<std::unique_ptr<Client>> thread_clients;
  std::uint64_t connect_failures = 0;
  if (o.clients > 0 && o.client_mode == "processes") {
    for (int i = 0; i < o.clients; ++i) {
      int ready[2], go[2];
      if (pipe(ready) != 0 || pipe(go) != 0) return 2;
      Child c;
      c.result_path = "/tmp/framegraph-load." + std::to_string(getpid()) + "." + std::to_string(i) + ".bin";
      std::vector<std::string> args = {
          SelfDir() + "/framegraph-load", "--server", "connect", "--domain", std::to_string(o.domain),
          "--mix", o.mix, "--batch-size", std::to_string(o.batch_size), "--frames", std::to_string(o.frames),
          "--depth", std::to_string(o.depth), "--publish-hz", std::to_string(o.publish_hz), "--rate",
          std::to_string(o.rate_hz), "--timeout-ms", std::to_string(o.timeout_ms), "--spin-us",
          std::to_string(o.spin_us), "--api", o.api, "--pipeline", std::to_string(o.pipeline), "--seed",
          std::to_string(o.seed), "--worker-first", std::to_string(i),
          "--worker-count", "1", "--worker-result", c.result_path, "--t0-ns", std::to_string(o.t0_ns)};
      if (!o.cyclone_config.empty()) {
        args.push_back("--cyclone-config");
        args.push_back(o.cyclone_config);
      }
      // At most 8 children discovering at once: 64 participants joining together on 2 cores
      // flood discovery (SPDP/SEDP are all-to-all) and miss WaitForServer's deadline.
      if (children.size() >= 8) {
        Child& older = children[children.size() - 8];
        char r = 0;
        if (read(older.ready_fd, &r, 1) != 1) ++connect_failures;
        older.ready_seen = true;
      }
      c.pid = Spawn(args, go[0], ready[1]);
      close(go[0]);
      close(ready[1]);
      c.ready_fd = ready[0];
      c.go_fd = go[1];
      if (c.pid <= 0) return 2;
      Track(c.pid);
      children.push_back(c);
    }
    for (auto& c : children) {
      char r = 0;
      if (!c.ready_seen && read(c.ready_fd, &r, 1) != 1) ++connect_failures;
    }
  } else if (o.clients > 0) {
    if (reuse_control) thread_clients.push_back(std::move(control_owner));
    for (int i = static_cast<int>(thread_clients.size()); i < o.clients; ++i) {
      thread_clients.push_back(std::make_unique<Client>(MakeClientOptions(o)));
    }
    for (auto& c : thread_clients) {
      if (!c->WaitForServer(20s)) ++connect_failures;
    }
  }

  // Let the publisher fill at least the interpolation window's start (0.5 s behind now).
  const std::int64_t pub_ready_ns = o.t0_ns + static_cast<std::int64_t>(o.warmup_s * 1e9);
  if (publisher && SystemNs() < pub_ready_ns) std::this_thread::sleep_for(std::chrono::nanoseconds(pub_ready_ns - SystemNs()));
  const double server_cpu0 = server_pid > 0 ? ReadProcStats(server_pid).cpu_s : 0;
  const double self_cpu0 = CpuSeconds(RUSAGE_SELF);

  const std::int64_t start_ns = SteadyNs() + 20'000'000;
  const std::int64_t end_ns = o.requests > 0 ? INT64_MAX / 2 : start_ns + static_cast<std::int64_t>(o.duration_s * 1e9);
  // Duration-bounded runs only: a --requests run has no end time to sample up to.
  std::optional<MachineBusySampler> busy_sampler;
  if (o.requests <= 0) busy_sampler.emplace(start_ns, end_ns);
  if (!children.empty()) {
    char line[128];
    const int n = std::snprintf(line, sizeof line, "%lld %lld %lld\n", static_cast<long long>(start_ns),
                                static_cast<long long>(end_ns), static_cast<long long>(per_client_requests));
    for (auto& c : children) {
      if (write(c.go_fd, line, static_cast<std::size_t>(n)) != n) ++connect_failures;
      close(c.go_fd);
    }
    double children_cpu = 0;
    for (auto& c : children) {
      int status = 0;
      rusage ru{};
      wait4(c.pid, &status, 0, &ru);
      children_cpu += static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                      static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
      ClientResult r;
      if (!ReadResult(c.result_path, &r) || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        ++connect_failures;
        std::fprintf(stderr, "framegraph-load: worker %d failed (status %d)\n", static_cast<int>(c.pid), status);
      }
      std::remove(c.result_path.c_str());
      close(c.ready_fd);
      results.push_back(std::move(r));
    }
    (void)children_cpu;
  } else if (!thread_clients.empty()) {
    results.resize(thread_clients.size());
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < thread_clients.size(); ++i) {
      threads.emplace_back(
          [&, i] { RunClient(o, static_cast<int>(i), *thread_clients[i], start_ns, end_ns, per_client_requests, &results[i]); });
    }
    for (auto& t : threads) t.join();
  } else {
    std::this_thread::sleep_until(Clock::time_point(std::chrono::nanoseconds(end_ns)));
  }
  const double children_cpu_s = CpuSeconds(RUSAGE_CHILDREN);
  const double self_cpu_s = CpuSeconds(RUSAGE_SELF) - self_cpu0;
  const double server_cpu_run = server_pid > 0 ? ReadProcStats(server_pid).cpu_s - server_cpu0 : -1;
  const double machine_busy_cores = busy_sampler ? busy_sampler->Join() : -1;

  // Publisher stops; then every transform it sent must show up in the server's count.
  if (publisher) publisher->Stop();
  const std::uint64_t sent = publisher ? publisher->sent() : 0;
  std::uint64_t received = 0, dropped = 0, server_errors = 0;
  bool healthy = false;
  const auto settle_deadline = Clock::now() + 5s;
  for (;;) {
    auto s = control.Stats(2s);
    if (s) {
      healthy = true;
      received = s->transforms_total - base_transforms;
      dropped = s->dropped_samples - base_dropped;
      server_errors = s->errors;
    } else {
      healthy = false;
    }
    if (!s || received + dropped >= sent || Clock::now() > settle_deadline) break;
    std::this_thread::sleep_for(20ms);
  }
  if (server_pid > 0 && waitpid(server_pid, nullptr, WNOHANG) != 0) healthy = false;
  const ProcStats server_stats = server_pid > 0 ? ReadProcStats(server_pid) : ProcStats{};

  Counts total;
  total.connect_failures = connect_failures;
  std::vector<std::uint32_t> all;
  std::vector<std::string> failures;
  for (auto& r : results) {
    total.Add(r.counts);
    all.insert(all.end(), r.latency_ns.begin(), r.latency_ns.end());
    for (auto& w : r.samples_of_failures) {
      if (failures.size() < 10) failures.push_back(w);
    }
  }
  const Percentiles p = ComputePercentiles(all);
  const double window_s =
      total.last_reply_ns > total.first_send_ns ? static_cast<double>(total.last_reply_ns - total.first_send_ns) * 1e-9 : 0;
  const double rps = window_s > 0 ? static_cast<double>(total.requests) / window_s : 0;
  // Every process's CPU on the machine (server, clients, publisher, anything else) per request.
  const double cpu_us_per_request = machine_busy_cores > 0 && rps > 0 ? machine_busy_cores / rps * 1e6 : -1;
  const double ops_s = window_s > 0 ? static_cast<double>(total.ops) / window_s : 0;
  const std::int64_t lost = static_cast<std::int64_t>(sent) - static_cast<std::int64_t>(received + dropped);

  if (server_pid > 0) {
    kill(server_pid, SIGTERM);
    const auto deadline = Clock::now() + 5s;
    int status = 0;
    while (waitpid(server_pid, &status, WNOHANG) == 0) {
      if (Clock::now() > deadline) {
        kill(server_pid, SIGKILL);
        waitpid(server_pid, &status, 0);
        break;
      }
      std::this_thread::sleep_for(10ms);
    }
  }

  if (o.json) {
    std::printf(
        "{\"clients\": %d, \"client_mode\": \"%s\", \"api\": \"%s\", \"pipeline\": %d, \"server_cpus\": \"%s\", "
        "\"client_cpus\": \"%s\", \"mix\": \"%s\", "
        "\"batch_size\": %d, \"frames\": %d, "
        "\"publish_hz\": %g, \"rate_hz\": %g, \"requests\": %" PRIu64 ", \"ops\": %" PRIu64 ", \"ok\": %" PRIu64
        ", \"wrong\": %" PRIu64 ", \"errors\": %" PRIu64 ", \"timeouts\": %" PRIu64 ", \"foreign_replies\": %" PRIu64
        ", \"late_replies\": %" PRIu64 ", \"throttled_sends\": %" PRIu64 ", \"connect_failures\": %" PRIu64
        ", \"duration_s\": %.3f, \"throughput_rps\": %.1f, \"ops_per_s\": %.1f, "
        "\"latency_us\": {\"p50\": %.2f, \"p90\": %.2f, \"p99\": %.2f, \"p999\": %.2f, \"max\": %.2f, \"mean\": %.2f}, "
        "\"publisher\": {\"transforms_sent\": %" PRIu64 ", \"samples\": %" PRIu64 ", \"late_ticks\": %" PRIu64
        ", \"send_errors\": %" PRIu64 ", \"active_s\": %.3f, \"transforms_per_s\": %.0f}, "
        "\"server\": {\"healthy\": %s, \"cpu_s\": %.3f, \"cpu_s_during_run\": %.3f, \"peak_rss_kb\": %ld, "
        "\"transforms_received\": %" PRIu64 ", \"dropped_samples\": %" PRIu64 ", \"lost_samples\": %lld, "
        "\"errors\": %" PRIu64 "}, "
        "\"load_cpu_s\": {\"self\": %.3f, \"children\": %.3f, \"process_total\": %.3f}, "
        "\"machine\": {\"busy_cores\": %.3f, \"cpu_us_per_request\": %.2f}, \"failures\": [",
        o.clients, o.client_mode.c_str(), o.api.c_str(), o.pipeline, o.server_cpus.c_str(), o.client_cpus.c_str(),
        o.mix.c_str(), o.batch_size, o.frames,
        o.publish_hz, o.rate_hz,
        total.requests, total.ops, total.ok, total.wrong, total.errors, total.timeouts, total.foreign, total.late,
        total.throttled, total.connect_failures, window_s, rps, ops_s, p.p50, p.p90, p.p99, p.p999, p.max, p.mean, sent,
        publisher ? publisher->samples() : 0, publisher ? publisher->late_ticks() : 0,
        publisher ? publisher->send_errors() : 0, publisher ? publisher->active_s() : 0.0,
        publisher && publisher->active_s() > 0 ? static_cast<double>(sent) / publisher->active_s() : 0.0,
        healthy ? "true" : "false", server_stats.cpu_s, server_cpu_run,
        server_stats.peak_rss_kb, received, dropped, static_cast<long long>(lost), server_errors, self_cpu_s,
        children_cpu_s, CpuSeconds(RUSAGE_SELF), machine_busy_cores, cpu_us_per_request);
    for (std::size_t i = 0; i < failures.size(); ++i) {
      std::printf("%s\"%s\"", i ? ", " : "", JsonEscape(failures[i]).c_str());
    }
    std::printf("]}\n");
  } else {
    std::printf("framegraph-load: %d clients (%s, %s calls, %d in flight each), mix %s, %d frames at %g Hz, domain %d\n",
                o.clients, o.client_mode.c_str(), o.api.c_str(), o.pipeline, o.mix.c_str(), o.frames, o.publish_hz,
                o.domain);
    std::printf("  %-22s %12" PRIu64 "   (ops %" PRIu64 ")\n", "requests", total.requests, total.ops);
    std::printf("  %-22s %12" PRIu64 "\n", "ok", total.ok);
    std::printf("  %-22s %12" PRIu64 "\n", "wrong", total.wrong);
    std::printf("  %-22s %12" PRIu64 "\n", "errors", total.errors);
    std::printf("  %-22s %12" PRIu64 "\n", "timeouts", total.timeouts);
    std::printf("  %-22s %12" PRIu64 " / %" PRIu64 "\n", "foreign / late replies", total.foreign, total.late);
    std::printf("  %-22s %12" PRIu64 "\n", "throttled sends", total.throttled);
    std::printf("  %-22s %12.1f req/s  (%.1f ops/s over %.2f s)\n", "throughput", rps, ops_s, window_s);
    std::printf("  %-22s p50 %.1f  p90 %.1f  p99 %.1f  p99.9 %.1f  max %.1f  (mean %.1f)\n", "latency us", p.p50,
                p.p90, p.p99, p.p999, p.max, p.mean);
    std::printf("  %-22s sent %" PRIu64 ", received %" PRIu64 ", dropped %" PRIu64 ", lost %lld\n", "transforms",
                sent, received, dropped, static_cast<long long>(lost));
    std::printf("  %-22s %s, cpu %.2f s (run %.2f s), peak RSS %ld kB\n", "server", healthy ? "healthy" : "UNHEALTHY",
                server_stats.cpu_s, server_cpu_run, server_stats.peak_rss_kb);
    std::printf("  %-22s self %.2f s, children %.2f s\n", "load generator cpu", self_cpu_s, children_cpu_s);
    std::printf("  %-22s %.2f cores busy, %.1f us of CPU per request (all processes)\n", "machine", machine_busy_cores,
                cpu_us_per_request);
    for (const auto& w : failures) std::printf("  failure: %s\n", w.c_str());
  }
  if (o.check) {
    const bool pass = total.wrong == 0 && total.errors == 0 && total.timeouts == 0 && total.foreign == 0 &&
                      total.late == 0 && total.connect_failures == 0 && total.ok == total.requests &&
                      total.requests > 0 && lost == 0 && dropped == 0 && healthy;
    if (!pass) std::fprintf(stderr, "framegraph-load: CHECK FAILED\n");
    return pass ? 0 : 1;
  }
  return 0;
}

}  // namespace
}  // namespace framegraph::load

int main(int argc, char** argv) {
  framegraph::load::Options o;
  CLI::App app{"framegraph-load: concurrent, checked load against framegraphd"};
  app.add_option("--server", o.server, "spawn (start framegraphd next to this binary) or connect")
      ->check(CLI::IsMember({"spawn", "connect"}));
  app.add_option("--domain", o.domain, "DDS domain id (spawn: default 150 + pid % 70)")->check(CLI::Range(0, 232));
  app.add_option("--cyclone-config", o.cyclone_config, "Cyclone XML for every participant (else CYCLONEDDS_URI / embedded)");
  app.add_option("--clients", o.clients, "concurrent clients, each its own DDS participant")->check(CLI::Range(0, 256));
  app.add_option("--client-mode", o.client_mode, "processes (one child process per client) or threads")
      ->check(CLI::IsMember({"processes", "threads"}));
  app.add_option("--mix", o.mix, "lookup|lookup-interp|batch|convert|mixed")
      ->check(CLI::IsMember({"lookup", "lookup-interp", "batch", "convert", "mixed"}));
  app.add_option("--batch-size", o.batch_size, "ops per batch request")->check(CLI::Range(1, 4096));
  app.add_option("--frames", o.frames, "frames the publisher streams (0: no publisher)")->check(CLI::Range(0, 100000));
  app.add_option("--depth", o.depth, "links per chain under world")->check(CLI::Range(1, 64));
  app.add_option("--publish-hz", o.publish_hz, "publisher rate")->check(CLI::Range(0.1, 10000.0));
  app.add_option("--publish-batch", o.publish_batch, "transforms per DDS sample")->check(CLI::Range(1, 65536));
  app.add_option("--publisher-history", o.publisher_history, "publisher writer KEEP_LAST depth (0: KEEP_ALL)");
  app.add_flag("!--no-publisher", o.publisher, "do not publish (another process does; --frames still describes it)");
  app.add_option("--duration", o.duration_s, "seconds of load")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--requests", o.requests, "total requests instead of a duration (split across clients)");
  app.add_option("--rate", o.rate_hz, "per-client request rate in Hz (0: closed loop, as fast as replies come)");
  app.add_option("--timeout-ms", o.timeout_ms, "per-request timeout")->check(CLI::Range(1, 60000));
  app.add_option("--spin-us", o.spin_us, "client spin before sleeping (-1: the client's default)");
  app.add_option("--api", o.api,
                 "sync: blocking calls, the caller waits for each reply; callback: callback-style async calls, "
                 "each completion sends the next request (like ddsperf's listener-mode ping)")
      ->check(CLI::IsMember({"sync", "callback"}));
  app.add_option("--server-cpus", o.server_cpus, "CPUs of the spawned framegraphd, e.g. 1 (default: no affinity)");
  app.add_option("--client-cpus", o.client_cpus,
                 "CPUs of the clients, the publisher and this process, e.g. 0 (default: no affinity)");
  app.add_option("--pipeline", o.pipeline, "requests in flight per client (--api callback only)")
      ->check(CLI::Range(1, 64));
  app.add_option("--warmup", o.warmup_s, "seconds the publisher runs before the clients start");
  app.add_option("--seed", o.seed, "random seed of the request streams");
  app.add_flag("--json", o.json, "one JSON object instead of the table");
  app.add_flag("--check", o.check, "exit 1 unless every reply was right and nothing was lost");
  app.add_option("--t0-ns", o.t0_ns, "publisher's first stamp (ns since the epoch; 0: the next whole second)");
  app.add_option("--worker-first", o.worker_first)->group("");
  app.add_option("--worker-count", o.worker_count)->group("");
  app.add_option("--worker-result", o.worker_result)->group("");
  CLI11_PARSE(app, argc, argv);
  // Every mix but convert looks up the published frames; with none there is nothing to ask for
  // (the request streams would pick from an empty range).
  if (o.frames == 0 && o.clients > 0 && o.mix != "convert") {
    std::fprintf(stderr, "framegraph-load: --mix %s needs --frames >= 1 (only --mix convert runs without frames)\n",
                 o.mix.c_str());
    return 2;
  }
  if (!o.server_cpus.empty() && o.server != "spawn") {
    std::fprintf(stderr, "framegraph-load: --server-cpus places the server it spawns; with --server connect, start it under taskset\n");
    return 2;
  }
  if (o.api == "sync" && o.pipeline != 1) {
    std::fprintf(stderr, "framegraph-load: --pipeline %d needs --api callback (a blocking caller has one request in flight)\n",
                 o.pipeline);
    return 2;
  }
  if (o.api == "callback" && o.rate_hz > 0) {
    std::fprintf(stderr, "framegraph-load: --rate paces blocking calls; use it with --api sync\n");
    return 2;
  }
  try {
    return framegraph::load::Main(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-load: %s\n", e.what());
    framegraph::load::KillAllTracked();
    return 2;
  }
}
