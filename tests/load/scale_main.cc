// framegraph-scale: in-process scale probes, framegraph's core::FrameGraph against ROS 1
// tf2::BufferCore, on the load generator's trajectory (chains of --depth links under "world").
//
//   framegraph-scale memory --impl framegraph|tf2 --frames F --history-s 10 --hz 100
//     RSS growth (VmRSS of /proc/self/status) while F frames each get history-s·hz samples,
//     as bytes per frame and per sample. Run each implementation in its own process.
//   framegraph-scale lookup --impl framegraph|tf2 --frames F [--samples N] [--lookups K]
//     ns per interpolated lookup between random frames (at most 2·depth edges, whatever F).
// Each prints one JSON line.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>


#include "args.h"
#include "framegraph/core/frame_graph.h"
#include "trajectory.h"
#if FRAMEGRAPH_LOAD_WITH_TF2
#include "tf2_baseline.h"
#endif

namespace framegraph::load {
namespace {

long RssKb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class Graph {
 public:
  explicit Graph(const std::string& impl, double cache_s) {
#if FRAMEGRAPH_LOAD_WITH_TF2
    if (impl == "tf2") tf2_ = std::make_unique<bench::Tf2Baseline>(cache_s);
#endif
    if (impl == "framegraph") {
      core::FrameGraphOptions o;
      o.cache_time = std::chrono::duration_cast<core::Duration>(std::chrono::duration<double>(cache_s));
      fg_ = std::make_unique<core::FrameGraph>(o);
    }
    if (!tf2_ && !fg_) throw std::invalid_argument("implementation '" + impl + "' is not available in this build");
  }
  void Insert(const std::string& parent, const std::string& child, std::int64_t t_ns, const core::RigidTransform& X) {
#if FRAMEGRAPH_LOAD_WITH_TF2
    if (tf2_) {
      const auto& q = X.rotation().quaternion();
      const double p[3] = {X.translation().x(), X.translation().y(), X.translation().z()};
      const double qq[4] = {q.w(), q.x(), q.y(), q.z()};
      tf2_->Insert(parent, child, static_cast<double>(t_ns) * 1e-9, p, qq);
      return;
    }
#endif
    (void)fg_->Set(parent, child, core::FromNanoseconds(t_ns), X, false);
  }
  /// Returns the x translation (so the work cannot be optimised away); NaN on failure.
  double Lookup(const std::string& target, const std::string& source, std::int64_t t_ns) {
#if FRAMEGRAPH_LOAD_WITH_TF2
    if (tf2_) {
      double stamp = 0, p[3] = {0, 0, 0}, q[4];
      std::string error;
      return tf2_->TryLookup(target, source, static_cast<double>(t_ns) * 1e-9, &stamp, p, q, &error) ? p[0] : kNaN;
    }
#endif
    auto r = fg_->Lookup(target, source, core::FromNanoseconds(t_ns));
    return r ? r->X_target_source.translation().x() : kNaN;
  }

 private:
#if FRAMEGRAPH_LOAD_WITH_TF2
  std::unique_ptr<bench::Tf2Baseline> tf2_;
#else
  std::unique_ptr<int> tf2_;
#endif
  std::unique_ptr<core::FrameGraph> fg_;
};

// tf2 (ROS 1) stores stamps as double seconds: stay near zero so both see exact grid stamps.
constexpr std::int64_t kT0 = 1'000'000'000;

void Fill(Graph& g, const Trajectory& traj, int samples, std::int64_t period_ns) {
  const auto n = static_cast<std::size_t>(traj.frames());
  std::vector<std::string> names(n), parents(n);
  for (std::size_t i = 0; i < n; ++i) {
    names[i] = Trajectory::Name(static_cast<int>(i));
    parents[i] = Trajectory::Name(traj.Parent(static_cast<int>(i)));
  }
  for (int k = 0; k < samples; ++k) {
    const std::int64_t t = kT0 + k * period_ns;
    for (int i = 0; i < traj.frames(); ++i) g.Insert(parents[static_cast<std::size_t>(i)], names[static_cast<std::size_t>(i)], t, traj.Link(i, t));
  }
}

int Memory(const std::string& impl, int frames, int depth, double history_s, double hz) {
  const long rss0 = RssKb();
  const auto samples = static_cast<int>(history_s * hz);
  const auto period_ns = static_cast<std::int64_t>(1e9 / hz);
  {
    Graph g(impl, history_s + 1.0);
    const Trajectory traj(frames, depth, kT0);
    Fill(g, traj, samples, period_ns);
    const long rss1 = RssKb();
    const double per_frame = static_cast<double>(rss1 - rss0) * 1024.0 / frames;
    std::printf("{\"probe\": \"memory\", \"impl\": \"%s\", \"frames\": %d, \"samples_per_frame\": %d, "
                "\"rss_delta_kb\": %ld, \"bytes_per_frame\": %.0f, \"bytes_per_sample\": %.1f}\n",
                impl.c_str(), frames, samples, rss1 - rss0, per_frame, per_frame / samples);
  }
  return 0;
}

int Lookup(const std::string& impl, int frames, int depth, int samples, int lookups) {
  const std::int64_t period_ns = 10'000'000;  // 100 Hz
  Graph g(impl, 10.0);
  const Trajectory traj(frames, depth, kT0);
  Fill(g, traj, samples, period_ns);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(0, frames - 1);
  std::uniform_int_distribution<std::int64_t> when(kT0 + period_ns, kT0 + (samples - 1) * period_ns - 1);
  struct Q {
    std::string target, source;
    std::int64_t t;
  };
  std::vector<Q> qs(4096);
  for (auto& q : qs) {
    q.target = Trajectory::Name(pick(rng));
    q.source = Trajectory::Name(pick(rng));
    q.t = when(rng);
  }
  double sink = 0;
  std::size_t failures = 0;
  for (int i = 0; i < 2000; ++i) sink += g.Lookup(qs[static_cast<std::size_t>(i) % qs.size()].target, qs[static_cast<std::size_t>(i) % qs.size()].source, qs[static_cast<std::size_t>(i) % qs.size()].t);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < lookups; ++i) {
    const Q& q = qs[static_cast<std::size_t>(i) % qs.size()];
    const double x = g.Lookup(q.target, q.source, q.t);
    if (x != x) ++failures;
    sink += x;
  }
  const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / lookups;
  std::printf("{\"probe\": \"lookup\", \"impl\": \"%s\", \"frames\": %d, \"depth\": %d, \"samples_per_frame\": %d, "
              "\"ns_per_lookup\": %.1f, \"failures\": %zu, \"sink\": %g}\n",
              impl.c_str(), frames, depth, samples, ns, failures, sink != sink ? 0.0 : 1.0);
  return 0;
}

}  // namespace
}  // namespace framegraph::load

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode != "memory" && mode != "lookup") {
    std::printf(
        "framegraph-scale memory|lookup [--impl framegraph|tf2] [--frames F] [--depth D]\n"
        "  memory: [--history-s 10] [--hz 100]   RSS growth per frame with history-s of samples at hz\n"
        "  lookup: [--samples 100] [--lookups 200000]   ns per interpolated lookup between random frames\n");
    return mode == "--help" || mode == "-h" ? 0 : 2;
  }
  framegraph::load::Args args(argc, argv, 2);
  const std::string impl = args.Str("impl", "framegraph");
  const int frames = static_cast<int>(args.Num("frames", 1000));
  const int depth = static_cast<int>(args.Num("depth", 4));
  const double history_s = mode == "memory" ? args.Num("history-s", 10) : 10;
  const double hz = mode == "memory" ? args.Num("hz", 100) : 100;
  const int samples = mode == "lookup" ? static_cast<int>(args.Num("samples", 100)) : 0;
  const int lookups = mode == "lookup" ? static_cast<int>(args.Num("lookups", 200000)) : 0;
  if (const std::string e = args.Error(); !e.empty() || frames < 1 || depth < 1 ||
                                          (mode == "lookup" && (samples < 3 || lookups < 1)) || hz <= 0) {
    std::fprintf(stderr, "framegraph-scale: %s\n", e.empty() ? "value out of range" : e.c_str());
    return 2;
  }
  try {
    if (mode == "memory") return framegraph::load::Memory(impl, frames, depth, history_s, hz);
    return framegraph::load::Lookup(impl, frames, depth, samples, lookups);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-scale: %s\n", e.what());
    return 2;
  }
}
