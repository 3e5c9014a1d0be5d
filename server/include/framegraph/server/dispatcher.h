#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/result.h"
#include "framegraph/core/service.h"
#include "framegraph/server/metrics.h"
#include "framegraph/server/scheduler.h"
#include "framegraph/server/work_queue.h"

namespace framegraph::server {

/// Who asked, and when: what a deferred answer needs to find its way back, and what the caller
/// may do.
struct RequestContext {
  ClientId client;
  std::uint64_t seq = 0;
  Timers::Clock::time_point received{};
  /// What a single-op request asked (server/metrics.h), so its result, also a deferred one, is
  /// counted under its op; kUnknownOp for a batch (counted op by op) or an undecodable request.
  OpKind op_kind = kUnknownOp;
  /// Whether the caller may change the graph or the pose streams (set, create_stream,
  /// delete_stream). The server decides it (server/authorization.h: under DDS Security, from the
  /// requesting participant's authenticated subject); the dispatcher only refuses the ops.
  bool may_mutate = true;
  /// The caller's authenticated subject when the server recognised it, for the refusal's text;
  /// nullptr otherwise. Outlives the request (the server keeps the text).
  const std::string* subject = nullptr;
};

/// Where deferred answers (wait_for_transform) go: the server's reply channel; a recorder in tests.
class Responder {
 public:
  virtual ~Responder() = default;
  /// May be called from any thread, also from inside Dispatch().
  virtual void Respond(const RequestContext& request, std::vector<core::ServiceResult> results) = 0;
};

/// The pose streams as the dispatcher sees them (server/pose_streams.h; a fake in tests).
class PoseStreamRegistry {
 public:
  virtual ~PoseStreamRegistry() = default;
  virtual core::Status Create(const core::CreateStreamOp& op) = 0;
  virtual core::Status Delete(const core::DeleteStreamOp& op) = 0;
  /// The graph changed (a set went in): on-change streams look again.
  virtual void GraphChanged() = 0;
};

/// Where what the service accepted (a set, a stream created or deleted) becomes durable, and with
/// replicas replicated, before it is acknowledged (server/snapshot.h; a recorder in tests). An
/// error becomes the op's reply: the change is then not acknowledged.
class AcceptedChanges {
 public:
  virtual ~AcceptedChanges() = default;
  virtual core::Status SetAccepted(const core::SetRequest& set) = 0;
  virtual core::Status StreamCreated(const core::CreateStreamOp& op) = 0;
  virtual core::Status StreamDeleted(const core::DeleteStreamOp& op) = 0;
};

/// What the stats op answers (server/stats.h; a fake in tests).
class StatsSource {
 public:
  virtual ~StatsSource() = default;
  virtual core::StatsSnapshot Snapshot() = 0;
};

struct DispatchLimits {
  std::size_t max_pending_waits = 65536;
  std::size_t max_pending_waits_per_client = 1024;
  core::Duration max_wait_timeout = std::chrono::hours(1);
  /// A set stamped more than this after the wall clock is refused; zero turns the check off.
  core::Duration future_stamp_tolerance = std::chrono::seconds(60);
};

/// Gives every service op its meaning: core requests through core::Execute against the graph, and
/// the service's own ops (waits, pose streams, the Graphviz text, stats, ping) through the
/// interfaces above. It knows nothing of DDS, threads or queues, so every op's behaviour is unit
/// tested directly (tests/unit/server/dispatcher_test.cc).
///
/// Dispatch is exhaustive by construction: it visits core::ServiceOp with one overload per
/// alternative, so an op kind added to the variant does not compile until it is answered here.
///
/// Authorization: an op that changes the graph or the pose streams (set, create_stream,
/// delete_stream) from a caller that may not (RequestContext::may_mutate) is answered with an
/// INVALID_ARGUMENT error naming the caller's subject and the config field
/// (authorization.mutatingSubjects), and never reaches the graph, the streams or the snapshot.
///
/// wait_for_transform requests are capped (per client and in total) and die with their client
/// (ForgetClient), so neither a burst nor a departed client can leave them behind.
///
/// Thread-safety: every method may be called concurrently (the graph is thread-safe; the wait
/// registry has its own lock). Non-copyable.
class Dispatcher {
 public:
  using WallClock = std::function<core::TimePoint()>;

  /// `accepted` may be null (nothing to make durable).
  Dispatcher(core::FrameGraph& graph, PoseStreamRegistry& streams, StatsSource& stats, Timers& timers,
             Responder& responder, DispatchLimits limits, WallClock wall_clock = {},
             AcceptedChanges* accepted = nullptr);
  ~Dispatcher();
  Dispatcher(const Dispatcher&) = delete;
  Dispatcher& operator=(const Dispatcher&) = delete;

  /// Answers one op: its result, or std::nullopt when the answer will come through the Responder
  /// (exactly once: the transform, its error, or the timeout).
  std::optional<core::ServiceResult> Dispatch(const core::ServiceOp& op, const RequestContext& request);

  /// One op of a request of several: only core requests may share a request (IsBatchable); any
  /// other op, and any op that could not be decoded, is answered with its error. A set in a batch
  /// is refused like a single one when `request` may not mutate.
  core::ServiceResult DispatchInBatch(const core::Result<core::ServiceOp>& op, const RequestContext& request);

  /// Cancels what `client` left behind (its pending waits), without answering.
  void ForgetClient(const ClientId& client);
  /// Cancels every pending wait without answering (shutdown).
  void CancelAllWaits();
  std::size_t pending_waits() const;

  /// The frame tree as Graphviz text (the graph op).
  static std::string GraphvizText(const std::vector<core::FrameInfo>& frames);

 private:
  struct Wait;
  core::ServiceResult Run(const core::Request& op, const RequestContext& request);
  std::optional<core::ServiceResult> StartWait(const core::WaitOp& op, const RequestContext& request);
  void FinishWait(const std::shared_ptr<Wait>& wait, core::Transformability outcome);

  core::FrameGraph& graph_;
  PoseStreamRegistry& streams_;
  StatsSource& stats_;
  Timers& timers_;
  Responder& responder_;
  const DispatchLimits limits_;
  WallClock wall_clock_;
  AcceptedChanges* accepted_;

  mutable std::mutex waits_mutex_;
  std::map<std::uint64_t, std::shared_ptr<Wait>> waits_;  // by id
  std::unordered_map<ClientId, std::size_t, ClientIdHash> waits_per_client_;
  std::uint64_t next_wait_id_ = 1;
};

}  // namespace framegraph::server
