#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/service.h"
#include "framegraph/server/dispatcher.h"
#include "framegraph/server/scheduler.h"

namespace framegraph::server {

/// Where pose samples go: the framegraph/pose DDS writer in the server, a recorder in tests.
class PoseSink {
 public:
  virtual ~PoseSink() = default;
  virtual void Publish(const core::PoseStreamSample& sample) = 0;
  /// The stream was deleted: subscribers should see it end.
  virtual void End(const std::string& stream) = 0;
};

/// The server's pose streams: each publishes X_target_source under its name, at a rate (a timer
/// tick) or on every change of the graph (rate 0). A sample is published only when its stamp is
/// new, so subscribers never see the same pose twice. `seq` is SeqOf(stamp): the same number for
/// the same sample from any replica (every replica runs every stream, StreamReplication), growing
/// along a stream, so a subscriber that switches replicas drops what is not newer.
///
/// Thread-safety: every method may be called from any thread; a stream's evaluations are
/// serialised by its own lock (a tick and an on-change evaluation may race). Non-copyable.
class PoseStreams final : public PoseStreamRegistry {
 public:
  /// With `publishing` false, streams evaluate nothing until StartPublishing(): a replica that is
  /// still catching up (catch_up.h) must not publish, since its samples would win subscribers
  /// over (OWNERSHIP EXCLUSIVE, by strength) from a graph that may still miss frames.
  PoseStreams(const core::FrameGraph& graph, PoseSink& sink, Timers& timers, std::size_t max_streams,
              bool publishing = true);
  ~PoseStreams() override;
  PoseStreams(const PoseStreams&) = delete;
  PoseStreams& operator=(const PoseStreams&) = delete;

  core::Status Create(const core::CreateStreamOp& op) override;
  core::Status Delete(const core::DeleteStreamOp& op) override;
  void GraphChanged() override;

  /// Starts publishing (idempotent): on-change streams evaluate now, rate streams at their next
  /// tick.
  void StartPublishing();
  bool publishing() const { return publishing_.load(std::memory_order_acquire); }

  std::size_t size() const;
  /// A sample's seq: nanoseconds from the wire's earliest time (-2^31 s, 1901-12-13T20:45:52Z)
  /// to `stamp`; strictly increasing with the stamp.
  static std::uint64_t SeqOf(core::TimePoint stamp);
  std::uint64_t published() const { return published_.load(std::memory_order_relaxed); }
  /// Evaluations whose lookup failed (an on-change stream counts a failure once per outage).
  std::uint64_t failures() const { return failures_.load(std::memory_order_relaxed); }

 private:
  struct Stream;
  void ScheduleTick(const std::shared_ptr<Stream>& stream, Timers::Clock::time_point at);
  /// Looks the stream's pose up and publishes it if it is new. Caller holds the stream's lock.
  void EvaluateLocked(Stream& stream, bool on_change);

  const core::FrameGraph& graph_;
  PoseSink& sink_;
  Timers& timers_;
  const std::size_t max_streams_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Stream>> streams_;
  std::atomic<bool> publishing_;
  std::atomic<int> on_change_streams_{0};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> failures_{0};
};

/// Checks a pose stream name: not empty, at most 256 bytes, no control characters.
core::Status ValidateStreamName(const std::string& name);

}  // namespace framegraph::server
