// framegraph-bench: FrameGraph lookups and inserts, side by side with tf2::BufferCore (ROS 1 tf2
// 0.7.6 from libtf2-dev) on the identical scenario when it is available.
//
// Scenario: chain world -> f1 -> ... -> f10, 100 stamps 10 ms apart per link, with translations
// and (non-identity) rotations that change over time; lookups are Lookup("world", "f10", t).
// The reader benchmarks run 1 or 2 reader threads while a writer thread updates the whole chain
// (10 inserts, one new stamp) every 1 ms; they report the total lookups per second of all readers.
//
// Shared memory (docs/shared-memory.md): BM_ShmProcess_* read a segment that a separate, forked
// writer process created and keeps beating, through a read-only mapping, as a client on the
// server's host does (issue 15's "a second process reading the server's segment"); BM_Shm_* read
// a segment this process writes itself (the 2-reader one needs a writer in the loop), and
// BM_ShmExecute_* the same through SegmentView::Execute (a Request and a Reply per call) instead
// of the direct SegmentView::Lookup.
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/segment.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/transport/shm.h"

#ifdef FRAMEGRAPH_BENCH_WITH_TF2
#include "tf2_baseline.h"
#endif

namespace {

using framegraph::core::FrameGraph;
using framegraph::core::FromSeconds;
using framegraph::core::RigidTransform;
using framegraph::core::Rotation;

constexpr int kLinks = 10;
constexpr int kStamps = 100;
constexpr double kT0 = 1000.0;  // seconds
constexpr double kDt = 0.01;

struct Edge {
  std::string parent;
  std::string child;
  double t;
  double p[3];
  double q[4];  // w, x, y, z
};

/// Link i (1-based) at time t: smooth, non-trivial motion.
Edge MakeEdge(int i, double t) {
  Edge e;
  // StrCat, not "f" + std::to_string(i): g++ 12 misreports that under -Wrestrict in Release
  // (GCC bug 105329).
  e.parent = i == 1 ? std::string("world") : framegraph::core::StrCat("f", std::to_string(i - 1));
  e.child = framegraph::core::StrCat("f", std::to_string(i));
  e.t = t;
  const double di = static_cast<double>(i);
  e.p[0] = 0.5 + 0.1 * di + 0.2 * std::sin(0.7 * t + di);
  e.p[1] = 0.3 * std::cos(0.5 * t + 2 * di);
  e.p[2] = 0.1 * di + 0.05 * std::sin(0.3 * t);
  const double roll = 0.3 * std::sin(1.1 * t + di);
  const double pitch = 0.2 * std::cos(0.9 * t + 0.5 * di);
  const double yaw = 0.5 + 0.4 * std::sin(0.6 * t + 0.3 * di) + 2.0 * t;
  const Eigen::Quaterniond q = Rotation::FromRollPitchYaw(roll, pitch, yaw).value().quaternion();
  e.q[0] = q.w();
  e.q[1] = q.x();
  e.q[2] = q.y();
  e.q[3] = q.z();
  return e;
}

/// CPU time of the calling thread, in ns.
std::int64_t ThreadCpuNs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double StampSeconds(int k) { return kT0 + kDt * k; }

/// Query times strictly between stamps, varying.
std::vector<double> QueryTimes(double first, double last, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(first + 0.001, last - 0.001);
  std::vector<double> times(1024);
  for (double& t : times) {
    t = u(rng);
    const double frac = std::fmod(t - kT0, kDt);
    if (frac < 1e-4 || frac > kDt - 1e-4) t += 0.003;
  }
  return times;
}

// ------------------------------------------------------------------------------------------ backends

struct FramegraphBackend {
  FrameGraph graph;
  void Insert(const Edge& e) {
    const auto R = Rotation::FromQuaternion(e.q[0], e.q[1], e.q[2], e.q[3]).value();
    const auto X = RigidTransform(R, Eigen::Vector3d(e.p[0], e.p[1], e.p[2]));
    if (!graph.Set(e.parent, e.child, FromSeconds(e.t), X, false, "bench").ok()) std::abort();
  }
  double Lookup(double t) const {
    const auto r = graph.Lookup("world", "f10", FromSeconds(t));
    if (!r.ok()) std::abort();
    return r->X_target_source.translation().x();
  }
  double LookupLatest() const {
    const auto r = graph.LookupLatest("world", "f10");
    if (!r.ok()) std::abort();
    return r->X_target_source.translation().x();
  }
};

/// Segment names unique to this run: the pid, and a count for each segment it makes.
std::string BenchSegmentName(const char* kind) {
  static std::atomic<int> next{0};
  return framegraph::core::StrCat("/framegraph-bench.", std::to_string(getpid()), ".", kind, ".",
                                  std::to_string(next.fetch_add(1)));
}

constexpr framegraph::core::SegmentCapacity kBenchSegment{64, 2048, 64};

std::unique_ptr<framegraph::transport::ShmSegmentOwner> CreateBenchSegment(const char* kind) {
  framegraph::transport::ShmSegmentOwner::Options o;
  o.name = BenchSegmentName(kind);
  o.bytes = *framegraph::core::SegmentBytes(kBenchSegment);
  o.beat_wait = std::chrono::milliseconds(0);
  auto owner = framegraph::transport::ShmSegmentOwner::Create(o);
  if (!owner) {
    std::fprintf(stderr, "framegraph-bench: %s\n", owner.error().message.c_str());
    std::abort();
  }
  return std::move(*owner);
}

framegraph::core::FrameGraphOptions MirroredInto(framegraph::core::SegmentWriter* w) {
  framegraph::core::FrameGraphOptions o;
  o.segment = w;
  return o;
}

template <typename Backend>
void Fill(Backend& b);

/// Reads of a segment through a read-only mapping: the direct path (kDirect, SegmentView::Lookup,
/// what a client's shared-memory lookup uses) or SegmentView::Execute.
template <bool kDirect>
struct SegmentReads {
  explicit SegmentReads(const std::string& name)
      : mapping(framegraph::transport::ShmMapping::Open(name).value()),
        view(*framegraph::core::SegmentView::Open(mapping.data(), mapping.size())) {}

  double At(framegraph::core::QueryTime t) const {
    if constexpr (kDirect) {
      // No answer (nullopt) is a read the writer kept tearing: the client retries it (ShmReader),
      // and so does the bench, counting it. An answer that is an error is a bug.
      for (int attempt = 0; attempt < 1000; ++attempt) {
        const auto r = view.Lookup("world", "f10", t);
        if (!r) {
          refused.fetch_add(1, std::memory_order_relaxed);
          continue;
        }
        if (!r->ok()) {
          std::fprintf(stderr, "framegraph-bench: segment lookup failed: %s\n", r->error().message.c_str());
          std::abort();
        }
        return (*r)->X_target_source.translation().x();
      }
      std::fprintf(stderr, "framegraph-bench: segment lookup refused 1000 times in a row\n");
      std::abort();
    } else {
      framegraph::core::LookupRequest r;
      r.query.target = "world";
      r.query.source = "f10";
      r.query.time = t.is_latest() ? framegraph::core::kTimeZero : t.time();
      const std::optional<framegraph::core::Reply> reply = view.Execute(framegraph::core::Request(std::move(r)));
      if (!reply) std::abort();
      const auto* l = std::get_if<framegraph::core::LookupReply>(&*reply);
      if (l == nullptr) std::abort();
      return l->transform.X_target_source.translation().x();
    }
  }
  double Lookup(double t) const { return At(framegraph::core::QueryTime::At(FromSeconds(t))); }
  double LookupLatest() const { return At(framegraph::core::QueryTime::Latest()); }

  framegraph::transport::ShmMapping mapping;
  framegraph::core::SegmentView view;
  mutable std::atomic<std::int64_t> refused{0};  ///< torn reads retried (kDirect)
};

/// The graph mirrored into a POSIX shared-memory segment (what framegraphd --shm keeps), read
/// through a second, read-only mapping of it in this process.
template <bool kDirect>
struct SharedMemoryBackend {
  SharedMemoryBackend()
      : owner(CreateBenchSegment("self")),
        writer(owner->data(), owner->size(), kBenchSegment, 1, std::chrono::seconds(10)),
        graph(MirroredInto(&writer)),
        reads((writer.Serve(), owner->name())) {}

  void Insert(const Edge& e) {
    const auto R = Rotation::FromQuaternion(e.q[0], e.q[1], e.q[2], e.q[3]).value();
    const auto X = RigidTransform(R, Eigen::Vector3d(e.p[0], e.p[1], e.p[2]));
    if (!graph.Set(e.parent, e.child, FromSeconds(e.t), X, false, "bench").ok()) std::abort();
  }
  double Lookup(double t) const { return reads.Lookup(t); }
  double LookupLatest() const { return reads.LookupLatest(); }

  std::unique_ptr<framegraph::transport::ShmSegmentOwner> owner;
  framegraph::core::SegmentWriter writer;
  FrameGraph graph;
  SegmentReads<kDirect> reads;
};

/// A segment written by another process: a forked child creates it, fills the chain, serves and
/// beats it every 100 ms (as framegraphd does), while this process only maps it read-only. The
/// child ends when this object closes its pipe, and also if this process dies (the pipe reaches
/// EOF, and PR_SET_PDEATHSIG), unlinking the segment on its way out; the destructor reaps it.
class SegmentWriterProcess {
 public:
  SegmentWriterProcess() : name_(BenchSegmentName("process")) {
    int to_child[2];
    int from_child[2];
    if (pipe(to_child) != 0 || pipe(from_child) != 0) std::abort();
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) std::abort();
    if (pid_ == 0) {
      close(to_child[1]);
      close(from_child[0]);
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(1);  // the parent died before the prctl
      _exit(RunChild(name_, to_child[0], from_child[1]));
    }
    close(to_child[0]);
    close(from_child[1]);
    to_child_ = to_child[1];
    char ready = 0;
    const ssize_t n = read(from_child[0], &ready, 1);
    close(from_child[0]);
    if (n != 1 || ready != 'r') {
      std::fprintf(stderr, "framegraph-bench: the segment writer process failed to start\n");
      Stop();
      std::abort();
    }
  }
  ~SegmentWriterProcess() { Stop(); }
  SegmentWriterProcess(const SegmentWriterProcess&) = delete;
  SegmentWriterProcess& operator=(const SegmentWriterProcess&) = delete;

  const std::string& name() const { return name_; }

 private:
  /// The child's whole life; returns its exit status. Its objects are destroyed before it returns,
  /// so the segment is unlinked.
  static int RunChild(const std::string& name, int from_parent, int to_parent) {
    {
      framegraph::transport::ShmSegmentOwner::Options o;
      o.name = name;
      o.bytes = *framegraph::core::SegmentBytes(kBenchSegment);
      o.beat_wait = std::chrono::milliseconds(0);
      auto owner = framegraph::transport::ShmSegmentOwner::Create(o);
      if (!owner) return 1;
      framegraph::core::SegmentWriter writer((*owner)->data(), (*owner)->size(), kBenchSegment, 2,
                                             std::chrono::seconds(10));
      FrameGraphBackendOver backend(&writer);
      Fill(backend);
      writer.Beat(framegraph::transport::MonotonicNs());
      writer.Serve();
      const char ready = 'r';
      if (write(to_parent, &ready, 1) != 1) return 1;
      pollfd p{from_parent, POLLIN, 0};
      // Until the parent closes its end (or dies): poll wakes with POLLIN/POLLHUP at EOF.
      while (poll(&p, 1, 100) == 0 || (p.revents == 0)) writer.Beat(framegraph::transport::MonotonicNs());
      writer.Close();
    }
    return 0;
  }
  struct FrameGraphBackendOver {
    explicit FrameGraphBackendOver(framegraph::core::SegmentWriter* w) : graph(MirroredInto(w)) {}
    void Insert(const Edge& e) {
      const auto R = Rotation::FromQuaternion(e.q[0], e.q[1], e.q[2], e.q[3]).value();
      const auto X = RigidTransform(R, Eigen::Vector3d(e.p[0], e.p[1], e.p[2]));
      if (!graph.Set(e.parent, e.child, FromSeconds(e.t), X, false, "bench").ok()) std::abort();
    }
    FrameGraph graph;
  };

  void Stop() {
    if (to_child_ >= 0) close(to_child_);
    to_child_ = -1;
    if (pid_ > 0) {
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    pid_ = -1;
  }

  std::string name_;
  pid_t pid_ = -1;
  int to_child_ = -1;
};

/// Lookups from a segment another process writes (SegmentWriterProcess), by the direct path.
struct SharedMemoryProcessBackend {
  SegmentWriterProcess writer;
  SegmentReads<true> reads{writer.name()};
  double Lookup(double t) const { return reads.Lookup(t); }
  double LookupLatest() const { return reads.LookupLatest(); }
};

#ifdef FRAMEGRAPH_BENCH_WITH_TF2
struct Tf2Backend {
  framegraph::bench::Tf2Baseline core{10.0};
  const std::string world = "world";
  const std::string f10 = "f10";
  void Insert(const Edge& e) {
    if (!core.Insert(e.parent, e.child, e.t, e.p, e.q)) std::abort();
  }
  double Lookup(double t) const { return core.LookupX(world, f10, t); }
  double LookupLatest() const { return core.LookupX(world, f10, 0); }
};
#endif

template <typename Backend>
void Fill(Backend& b) {
  for (int k = 0; k < kStamps; ++k) {
    for (int i = 1; i <= kLinks; ++i) b.Insert(MakeEdge(i, StampSeconds(k)));
  }
}
/// Its writer process filled it.
template <>
void Fill(SharedMemoryProcessBackend&) {}

// ------------------------------------------------------------------------------------------ benchmarks

template <typename Backend>
void LookupInterpolated(benchmark::State& state) {
  auto b = std::make_unique<Backend>();
  Fill(*b);
  const std::vector<double> times = QueryTimes(StampSeconds(0), StampSeconds(kStamps - 1), 42);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(b->Lookup(times[i++ & 1023]));
  }
  state.SetItemsProcessed(state.iterations());
}

template <typename Backend>
void LookupLatest(benchmark::State& state) {
  auto b = std::make_unique<Backend>();
  Fill(*b);
  for (auto _ : state) {
    benchmark::DoNotOptimize(b->LookupLatest());
  }
  state.SetItemsProcessed(state.iterations());
}

template <typename Backend>
void Insert(benchmark::State& state) {
  auto b = std::make_unique<Backend>();
  Fill(*b);
  std::vector<Edge> edges;
  for (int k = 0; k < 100; ++k) {
    for (int i = 1; i <= kLinks; ++i) edges.push_back(MakeEdge(i, StampSeconds(k)));
  }
  std::int64_t n = 0;
  for (auto _ : state) {
    Edge& e = edges[static_cast<std::size_t>(n % 1000)];
    e.t = StampSeconds(kStamps + static_cast<int>(n / kLinks));
    b->Insert(e);
    ++n;
  }
  state.SetItemsProcessed(state.iterations());
}

/// `readers` reader threads (this one plus readers-1 helpers) under a 1 kHz chain writer.
template <typename Backend>
void LookupUnderWriter(benchmark::State& state, int readers) {
  auto b = std::make_unique<Backend>();
  Fill(*b);
  std::atomic<double> newest{StampSeconds(kStamps - 1)};
  std::atomic<bool> stop_writer{false};
  std::thread writer([&] {
    int k = kStamps;
    auto next = std::chrono::steady_clock::now();
    while (!stop_writer.load(std::memory_order_relaxed)) {
      next += std::chrono::milliseconds(1);
      std::this_thread::sleep_until(next);
      const double t = StampSeconds(k++);
      for (int i = 1; i <= kLinks; ++i) b->Insert(MakeEdge(i, t));
      newest.store(t, std::memory_order_relaxed);
    }
  });
  // Readers look up at times 50..900 ms behind the newest stamp, refreshing the window now and then.
  const auto reader_loop = [&](std::uint32_t seed, const std::atomic<bool>& stop, std::int64_t* count,
                               std::int64_t* cpu_ns) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> back(0.05, 0.9);
    std::vector<double> offsets(256);
    for (double& o : offsets) o = back(rng);
    std::int64_t n = 0;
    double base = newest.load(std::memory_order_relaxed);
    const std::int64_t cpu0 = ThreadCpuNs();
    while (!stop.load(std::memory_order_relaxed)) {
      if ((n & 255) == 0) base = newest.load(std::memory_order_relaxed);
      benchmark::DoNotOptimize(b->Lookup(base - offsets[static_cast<std::size_t>(n & 255)]));
      ++n;
    }
    *cpu_ns = ThreadCpuNs() - cpu0;
    *count = n;
  };
  std::atomic<bool> stop_helpers{false};
  std::vector<std::int64_t> helper_counts(static_cast<std::size_t>(readers - 1), 0);
  std::vector<std::int64_t> helper_cpu(static_cast<std::size_t>(readers - 1), 0);
  std::vector<std::thread> helpers;
  for (int r = 1; r < readers; ++r) {
    helpers.emplace_back(reader_loop, 100U + static_cast<std::uint32_t>(r), std::cref(stop_helpers),
                         &helper_counts[static_cast<std::size_t>(r - 1)], &helper_cpu[static_cast<std::size_t>(r - 1)]);
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> back(0.05, 0.9);
  std::vector<double> offsets(256);
  for (double& o : offsets) o = back(rng);
  std::int64_t n = 0;
  double base = newest.load(std::memory_order_relaxed);
  const std::int64_t cpu0 = ThreadCpuNs();
  for (auto _ : state) {
    if ((n & 255) == 0) base = newest.load(std::memory_order_relaxed);
    benchmark::DoNotOptimize(b->Lookup(base - offsets[static_cast<std::size_t>(n & 255)]));
    ++n;
  }
  std::int64_t cpu_total = ThreadCpuNs() - cpu0;
  stop_helpers.store(true);
  for (auto& h : helpers) h.join();
  for (const std::int64_t c : helper_cpu) cpu_total += c;
  stop_writer.store(true);
  writer.join();
  std::int64_t total = n;
  for (const std::int64_t c : helper_counts) total += c;
  state.SetItemsProcessed(total);
  // Load-independent contention measure: reader CPU time per lookup over all reader threads. If
  // readers do not contend, it stays flat from 1 to 2 readers.
  state.counters["reader_cpu_ns_per_lookup"] = static_cast<double>(cpu_total) / static_cast<double>(total);
  if constexpr (requires { b->reads.refused; }) {
    state.counters["torn_reads_retried"] = static_cast<double>(b->reads.refused.load());
  }
}

void BM_Lookup_Chain10_Interpolated(benchmark::State& state) { LookupInterpolated<FramegraphBackend>(state); }
void BM_Lookup_Chain10_Latest(benchmark::State& state) { LookupLatest<FramegraphBackend>(state); }
void BM_Insert(benchmark::State& state) { Insert<FramegraphBackend>(state); }
void BM_Lookup_Chain10_1Reader(benchmark::State& state) { LookupUnderWriter<FramegraphBackend>(state, 1); }
void BM_Lookup_Chain10_2Readers(benchmark::State& state) { LookupUnderWriter<FramegraphBackend>(state, 2); }
BENCHMARK(BM_Lookup_Chain10_Interpolated);
void BM_ShmProcess_Lookup_Chain10_Interpolated(benchmark::State& state) {
  LookupInterpolated<SharedMemoryProcessBackend>(state);
}
void BM_ShmProcess_Lookup_Chain10_Latest(benchmark::State& state) { LookupLatest<SharedMemoryProcessBackend>(state); }
BENCHMARK(BM_ShmProcess_Lookup_Chain10_Interpolated);
BENCHMARK(BM_ShmProcess_Lookup_Chain10_Latest);
void BM_Shm_Lookup_Chain10_Interpolated(benchmark::State& state) { LookupInterpolated<SharedMemoryBackend<true>>(state); }
void BM_Shm_Lookup_Chain10_Latest(benchmark::State& state) { LookupLatest<SharedMemoryBackend<true>>(state); }
void BM_Shm_Lookup_Chain10_2Readers(benchmark::State& state) { LookupUnderWriter<SharedMemoryBackend<true>>(state, 2); }
void BM_ShmExecute_Lookup_Chain10_Interpolated(benchmark::State& state) {
  LookupInterpolated<SharedMemoryBackend<false>>(state);
}
void BM_ShmExecute_Lookup_Chain10_Latest(benchmark::State& state) { LookupLatest<SharedMemoryBackend<false>>(state); }
BENCHMARK(BM_Shm_Lookup_Chain10_Interpolated);
BENCHMARK(BM_Shm_Lookup_Chain10_Latest);
BENCHMARK(BM_ShmExecute_Lookup_Chain10_Interpolated);
BENCHMARK(BM_ShmExecute_Lookup_Chain10_Latest);
BENCHMARK(BM_Shm_Lookup_Chain10_2Readers)->UseRealTime();
BENCHMARK(BM_Lookup_Chain10_Latest);
BENCHMARK(BM_Insert);
BENCHMARK(BM_Lookup_Chain10_1Reader)->UseRealTime();
BENCHMARK(BM_Lookup_Chain10_2Readers)->UseRealTime();

#ifdef FRAMEGRAPH_BENCH_WITH_TF2
void BM_Tf2_Lookup_Chain10_Interpolated(benchmark::State& state) { LookupInterpolated<Tf2Backend>(state); }
void BM_Tf2_Lookup_Chain10_Latest(benchmark::State& state) { LookupLatest<Tf2Backend>(state); }
void BM_Tf2_Insert(benchmark::State& state) { Insert<Tf2Backend>(state); }
void BM_Tf2_Lookup_Chain10_1Reader(benchmark::State& state) { LookupUnderWriter<Tf2Backend>(state, 1); }
void BM_Tf2_Lookup_Chain10_2Readers(benchmark::State& state) { LookupUnderWriter<Tf2Backend>(state, 2); }
BENCHMARK(BM_Tf2_Lookup_Chain10_Interpolated);
BENCHMARK(BM_Tf2_Lookup_Chain10_Latest);
BENCHMARK(BM_Tf2_Insert);
BENCHMARK(BM_Tf2_Lookup_Chain10_1Reader)->UseRealTime();
BENCHMARK(BM_Tf2_Lookup_Chain10_2Readers)->UseRealTime();
#endif

}  // namespace

BENCHMARK_MAIN();
