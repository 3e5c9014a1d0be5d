// framegraph-tf2-listener: a consumer in tf2's model, for the per-client cost comparison. Like a
// tf2_ros::TransformListener, it subscribes to *all* of the transform topic (framegraph/tf) and
// keeps its own buffer (ROS 1 tf2::BufferCore, or core::FrameGraph with --buffer framegraph),
// and it looks a transform up in its own buffer at --lookup-hz. It runs --duration seconds and
// prints one JSON line: samples and transforms received, inserts, lookups, its own CPU seconds.
//
// Loopback only: it uses the embedded default config, CYCLONEDDS_URI, or --cyclone-config.
#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>


#include "args.h"
#include "cpu_time.h"
#include "framegraph.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#if FRAMEGRAPH_LOAD_WITH_TF2
#include "tf2_baseline.h"
#endif

namespace framegraph::load {
namespace {

/// The consumer's own buffer: tf2's BufferCore or framegraph's core graph. setTransform-like
/// inserts come from the DDS listener thread, lookups from the main thread; tf2's BufferCore
/// locks internally, as FrameGraph does.
class Buffer {
 public:
  explicit Buffer(const std::string& kind) : kind_(kind) {
#if FRAMEGRAPH_LOAD_WITH_TF2
    if (kind == "tf2") tf2_ = std::make_unique<bench::Tf2Baseline>(10.0);
#endif
    if (kind == "framegraph") graph_ = std::make_unique<core::FrameGraph>();
    if (!tf2_ && !graph_) throw std::invalid_argument("buffer '" + kind + "' is not available in this build");
  }
  bool Insert(const framegraph_wire_StampedTransform& t) {
    const double p[3] = {t.X_parent_child.translation.x, t.X_parent_child.translation.y, t.X_parent_child.translation.z};
    const double q[4] = {t.X_parent_child.rotation.w, t.X_parent_child.rotation.x, t.X_parent_child.rotation.y,
                         t.X_parent_child.rotation.z};
#if FRAMEGRAPH_LOAD_WITH_TF2
    if (tf2_) {
      const double t_s = static_cast<double>(t.stamp.sec) + static_cast<double>(t.stamp.nanosec) * 1e-9;
      return tf2_->Insert(t.parent_frame, t.child_frame, t_s, p, q);
    }
#endif
    const core::TimePoint stamp = core::FromNanoseconds(static_cast<std::int64_t>(t.stamp.sec) * 1'000'000'000 +
                                                        static_cast<std::int64_t>(t.stamp.nanosec));
    const core::RigidTransform X(core::Rotation::MakeUnchecked(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized()),
                                 Eigen::Vector3d(p[0], p[1], p[2]));
    return static_cast<bool>(graph_->Set(t.parent_frame, t.child_frame, stamp, X, false));
  }
  bool Lookup(const std::string& target, const std::string& source) {
#if FRAMEGRAPH_LOAD_WITH_TF2
    if (tf2_) {
      double stamp = 0, p[3], q[4];
      std::string error;
      return tf2_->TryLookup(target, source, 0, &stamp, p, q, &error);
    }
#endif
    return static_cast<bool>(graph_->LookupLatest(target, source));
  }

 private:
  std::string kind_;
#if FRAMEGRAPH_LOAD_WITH_TF2
  std::unique_ptr<bench::Tf2Baseline> tf2_;
#else
  std::unique_ptr<int> tf2_;
#endif
  std::unique_ptr<core::FrameGraph> graph_;
};

struct State {
  Buffer* buffer = nullptr;
  std::atomic<std::uint64_t> samples{0};
  std::atomic<std::uint64_t> transforms{0};
  std::atomic<std::uint64_t> inserted{0};
};

void OnData(dds_entity_t reader, void* arg) {
  auto* st = static_cast<State*>(arg);
  try {
    transport::TakeEach<framegraph_wire_TransformBatch>(reader, [st](const framegraph_wire_TransformBatch& b) {
      st->samples.fetch_add(1, std::memory_order_relaxed);
      st->transforms.fetch_add(b.transforms._length, std::memory_order_relaxed);
      std::uint64_t ok = 0;
      for (std::uint32_t k = 0; k < b.transforms._length; ++k) ok += st->buffer->Insert(b.transforms._buffer[k]) ? 1u : 0u;
      st->inserted.fetch_add(ok, std::memory_order_relaxed);
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-tf2-listener: %s\n", e.what());
  }
}

int Main(int domain, const std::string& cyclone_config, const std::string& buffer_kind, double duration_s,
         double lookup_hz, int frames) {
  Buffer buffer(buffer_kind);
  State st;
  st.buffer = &buffer;
  transport::Participant participant(static_cast<dds_domainid_t>(domain), cyclone_config);
  transport::Entity topic =
      transport::CreateTopic(participant.get(), &framegraph_wire_TransformBatch_desc, transport::kTfTopic);
  transport::Listener listener(&st);
  dds_lset_data_available_arg(listener.get(), &OnData, &st, true);
  const double cpu0 = CpuSeconds(RUSAGE_SELF);
  transport::Entity reader(
      dds_create_reader(participant.get(), topic.get(), transport::TfReaderQos().get(), listener.get()),
      "dds_create_reader(tf)");
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(duration_s));
  std::mt19937 rng(42);
  std::uint64_t lookups = 0, lookup_ok = 0;
  for (std::int64_t k = 1;; ++k) {
    const auto at = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(static_cast<double>(k) / lookup_hz));
    if (at >= end) break;
    std::this_thread::sleep_until(at);
    if (frames > 0) {
      const int s = std::uniform_int_distribution<int>(0, frames - 1)(rng);
      ++lookups;
      lookup_ok += buffer.Lookup("world", core::StrCat("f", std::to_string(s))) ? 1u : 0u;
    }
  }
  std::this_thread::sleep_until(end);
  reader.reset();
  std::printf("{\"buffer\": \"%s\", \"duration_s\": %.3f, \"samples\": %llu, \"transforms\": %llu, \"inserted\": %llu, "
              "\"lookups\": %llu, \"lookups_ok\": %llu, \"cpu_s\": %.3f, \"process_cpu_s\": %.3f}\n",
              buffer_kind.c_str(), duration_s, static_cast<unsigned long long>(st.samples.load()),
              static_cast<unsigned long long>(st.transforms.load()), static_cast<unsigned long long>(st.inserted.load()),
              static_cast<unsigned long long>(lookups), static_cast<unsigned long long>(lookup_ok), CpuSeconds(RUSAGE_SELF) - cpu0,
              CpuSeconds(RUSAGE_SELF));
  return 0;
}

}  // namespace
}  // namespace framegraph::load

int main(int argc, char** argv) {
  framegraph::load::Args args(argc, argv, 1);
  if (argc > 1 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::printf(
        "framegraph-tf2-listener: a tf2-model consumer (subscribes to all of framegraph/tf, keeps its own buffer)\n"
        "  --domain N          DDS domain id (0)\n"
        "  --cyclone-config F  Cyclone XML (else CYCLONEDDS_URI / embedded loopback)\n"
        "  --buffer B          tf2 (ROS 1 tf2::BufferCore, default) or framegraph (core::FrameGraph)\n"
        "  --duration S        seconds to run (10)\n"
        "  --lookup-hz R       local lookups per second, world -> random f<i> (10)\n"
        "  --frames N          frames f0..f<N-1> to look up (0: no lookups)\n");
    return 0;
  }
  const int domain = static_cast<int>(args.Num("domain", 0));
  const std::string cyclone_config = args.Str("cyclone-config", "");
  const std::string buffer = args.Str("buffer", "tf2");
  const double duration_s = args.Num("duration", 10);
  const double lookup_hz = args.Num("lookup-hz", 10);
  const int frames = static_cast<int>(args.Num("frames", 0));
  if (const std::string e = args.Error(); !e.empty() || domain < 0 || domain > 232 || duration_s <= 0 ||
                                          duration_s > 3600 || lookup_hz <= 0) {
    std::fprintf(stderr, "framegraph-tf2-listener: %s\n", e.empty() ? "value out of range" : e.c_str());
    return 2;
  }
  try {
    return framegraph::load::Main(domain, cyclone_config, buffer, duration_s, lookup_hz, frames);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-tf2-listener: %s\n", e.what());
    return 2;
  }
}
