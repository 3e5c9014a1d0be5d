#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <dds/dds.h>
#include <spdlog/logger.h>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/transport/entity.h"

namespace framegraph::server {

/// Transforms in: readers on framegraph/tf, framegraph/tf_static and (optionally) ROS 2's rt/tf and
/// rt/tf_static, each sample's transforms set into the graph on the Cyclone thread that delivered
/// it (the graph serialises writers; readers never wait for them). Bad samples are counted drops by
/// reason, never errors: a publisher cannot stop ingest.
///
/// Thread-safety: the counters may be read from any thread. Non-copyable, non-movable (Cyclone
/// holds pointers into it). The destructor deletes the readers, waiting for running listeners.
class Ingest {
 public:
  struct Options {
    bool ros2 = true;
    /// A dynamic transform stamped more than this after the wall clock is dropped; zero: no check.
    core::Duration future_stamp_tolerance = std::chrono::seconds(60);
    /// This replica's own authority (Replication::authority()): its own samples, which its readers
    /// receive too, are skipped (the set is in the graph already).
    std::string own_authority;
  };
  /// Why a transform was not taken.
  struct Drops {
    std::atomic<std::uint64_t> invalid{0};    ///< the graph refused it (bad name, rotation, old data ...)
    std::atomic<std::uint64_t> future{0};     ///< stamped too far ahead of the wall clock
    std::atomic<std::uint64_t> oversize{0};   ///< in a sample of more than kMaxTransformsPerSample
    std::uint64_t total() const { return invalid.load() + future.load() + oversize.load(); }
  };
  /// Called after each batch of samples that changed the graph (on-change pose streams).
  using OnChange = std::function<void()>;
  /// Called (on the Cyclone thread) for each transform taken that another replica accepted
  /// through the service (authority "framegraph-service:..."): Replication::Adopt, DurableState.
  using OnServiceSet = std::function<void(const core::SetRequest& set)>;

  Ingest(dds_entity_t participant, core::FrameGraph& graph, Options options, OnChange on_change,
         std::shared_ptr<spdlog::logger> log, OnServiceSet on_service_set = {});
  ~Ingest();
  Ingest(const Ingest&) = delete;
  Ingest& operator=(const Ingest&) = delete;

  std::uint64_t transforms() const { return transforms_.load(std::memory_order_relaxed); }
  const Drops& drops() const { return drops_; }

  /// Sets one transform as ingest does (the checks, the counters). Public so that the same path
  /// serves the config's static transforms and unit tests.
  bool Take(const core::SetRequest& set);

 private:
  struct Reader;
  void AddReader(const char* topic, bool is_static, bool ros);
  static void OnData(dds_entity_t reader, void* arg);

  dds_entity_t participant_;
  core::FrameGraph& graph_;
  const Options options_;
  OnChange on_change_;
  std::shared_ptr<spdlog::logger> log_;
  OnServiceSet on_service_set_;
  std::atomic<std::uint64_t> transforms_{0};
  Drops drops_;
  std::vector<std::unique_ptr<Reader>> readers_;
};

}  // namespace framegraph::server
