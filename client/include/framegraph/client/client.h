#pragma once

// framegraph::Client — the C++ client of framegraphd over Cyclone DDS.
//
// Vocabulary (tf2's, at the edge): Lookup(target = A, source = B) returns X_AB, frame B's pose in
// frame A, which maps points measured in B into A. Times are core::TimePoint (ns since the epoch);
// core::kTimeZero means "latest available".
//
// Errors: every call returns core::Result / core::Reply; nothing throws after construction. A call
// that gets no reply in time returns core::ErrorCode::kTimeout with a message that says so; this
// is also what calls in flight get when the server goes away. After a server restart the client
// reconnects by itself (DDS rediscovery): later calls just work.
//
// Thread-safety: every method may be called concurrently from any number of threads.
// Pose callbacks and the completion callbacks of the callback-style async calls run on a Cyclone
// thread (a completion may also run on the client's own timeout thread): keep them short, and do
// not make synchronous calls from them (the reply would have to be delivered by the very thread
// that waits for it). Starting another callback-style call from a completion is fine; that is how
// a caller keeps requests in flight without a thread of its own.

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "framegraph/core/requests.h"
#include "framegraph/core/service.h"
#include "framegraph/core/result.h"
#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/time.h"
#include "framegraph/transport/domain.h"

namespace framegraph {

struct ClientOptions {
  /// DDS domain of the server.
  int domain_id = 0;
  /// Cyclone XML file; "" = CYCLONEDDS_URI if set, else the embedded loopback default.
  std::string cyclone_config;
  /// Timeout of the overloads that take none.
  std::chrono::milliseconds default_timeout{2000};
  /// How long a synchronous caller spins on its reply before it sleeps in the kernel. A wake-up
  /// costs ~12 µs on the target VM, about one whole DDS round trip, so spinning pays for short
  /// replies. 0 disables spinning. The client spins only while its recent round trips (an
  /// average) fit in this budget, so it stops spinning by itself when the server is loaded.
  std::chrono::microseconds spin{100};
};

/// One sample of a pose stream: X_target_source at stamp, `seq` counting the stream's samples.
using PoseUpdate = core::PoseStreamSample;

class PoseSubscription;

class Client {
 public:
  using Duration = std::chrono::nanoseconds;
  using StampedResult = core::Result<core::StampedTransform>;
  /// Completion of a callback-style async call; called exactly once, never from inside the call
  /// that started it (except for a call started while the Client is being destroyed, which
  /// completes at once with kTimeout "client destroyed").
  using ResultsCallback = std::function<void(std::vector<core::ServiceResult>)>;

  /// Creates the client's own DDS participant and endpoints. Throws transport::DdsError.
  explicit Client(ClientOptions options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// Waits until the request/reply endpoints are matched and the server answers a ping.
  bool WaitForServer(Duration timeout);

  /// X_target_source at `time` (kTimeZero = latest common time).
  StampedResult Lookup(const std::string& target, const std::string& source, core::TimePoint time = core::kTimeZero);
  StampedResult Lookup(const std::string& target, const std::string& source, core::TimePoint time, Duration timeout);
  /// Time travel: target at target_time, source at source_time, through `fixed`.
  StampedResult Lookup(const std::string& target, core::TimePoint target_time, const std::string& source,
                       core::TimePoint source_time, const std::string& fixed, Duration timeout);
  std::future<StampedResult> LookupAsync(const std::string& target, const std::string& source, core::TimePoint time,
                                         Duration timeout);
  /// The same, completing through `done` (see ResultsCallback) instead of a future.
  void LookupAsync(const std::string& target, const std::string& source, core::TimePoint time, Duration timeout,
                   std::function<void(StampedResult)> done);

  /// Whether the lookup would succeed now; the reply carries the reason when it would not.
  core::Result<core::CanTransformReply> CanTransform(const std::string& target, const std::string& source,
                                                     core::TimePoint time, Duration timeout);
  std::future<core::Result<core::CanTransformReply>> CanTransformAsync(const std::string& target,
                                                                       const std::string& source, core::TimePoint time,
                                                                       Duration timeout);

  /// Waits on the server (no polling) until the lookup is possible, then returns it; kTimeout
  /// after `timeout`.
  StampedResult WaitForTransform(const std::string& target, const std::string& source, core::TimePoint time,
                                 Duration timeout);
  std::future<StampedResult> WaitForTransformAsync(const std::string& target, const std::string& source,
                                                   core::TimePoint time, Duration timeout);

  /// Inserts X_PC; returns after the server has put it into the graph (acknowledged).
  core::Status Set(const std::string& parent, const std::string& child, core::TimePoint stamp,
                   const core::RigidTransform& X_PC, bool is_static, Duration timeout);

  /// p_TQ = X_TS · p_SQ.
  core::Result<Eigen::Vector3d> TransformPoint(const std::string& target, const std::string& source,
                                               core::TimePoint time, const Eigen::Vector3d& p_SQ, Duration timeout);
  /// X_TQ = X_TS · X_SQ.
  core::Result<core::PoseOutput> TransformPose(const std::string& target, const std::string& source,
                                               core::TimePoint time, const core::PoseInput& X_SQ, Duration timeout);
  core::Result<core::ConvertReply> Convert(const core::ConvertRequest& request, Duration timeout);
  core::Result<std::vector<core::FrameInfo>> ListFrames(Duration timeout);
  /// The frame tree as Graphviz text.
  core::Result<std::string> Graph(Duration timeout);
  core::Result<core::StatsSnapshot> Stats(Duration timeout);

  /// Any core request, answered by the server's core::Execute: the same Reply `batch --local` gives.
  core::Reply Execute(const core::Request& request, Duration timeout);
  /// Many requests in one round trip, answered in order (at most transport::kMaxBatchOps). On a
  /// timeout every reply is the timeout Error.
  std::vector<core::Reply> Batch(const std::vector<core::Request>& requests, Duration timeout);

  /// Pose streams on the server (rate_hz 0 = on every change).
  core::Status CreatePoseStream(const std::string& name, const std::string& target, const std::string& source,
                                double rate_hz, Duration timeout);
  core::Status DeletePoseStream(const std::string& name, Duration timeout);
  /// Calls `callback` for each sample of stream `name` (the last one first, if any). Drop the
  /// returned object to unsubscribe.
  std::unique_ptr<PoseSubscription> SubscribePose(const std::string& name, std::function<void(const PoseUpdate&)> callback);

  /// The lowest-level call: ops out, results back, in order. Never throws.
  std::vector<core::ServiceResult> Call(std::vector<core::ServiceOp> ops, Duration timeout);
  std::future<std::vector<core::ServiceResult>> CallAsync(std::vector<core::ServiceOp> ops, Duration timeout);
  /// The same, completing through `done`: no thread blocks, and `done` may start the next call.
  void CallAsync(std::vector<core::ServiceOp> ops, Duration timeout, ResultsCallback done);

  /// This client's id on the wire (its reply reader's GUID).
  transport::Guid128 id() const;
  /// Replies taken that were addressed to another client: 0 thanks to the reader-side filter.
  std::uint64_t foreign_replies() const;
  /// Replies that arrived after their call had timed out.
  std::uint64_t late_replies() const;
  /// Request writes that Cyclone throttled (too much unacknowledged data) and that were retried.
  std::uint64_t throttled_sends() const;
  dds_entity_t participant() const;
  const ClientOptions& options() const { return options_; }

 private:
  class Impl;
  ClientOptions options_;
  std::unique_ptr<Impl> impl_;
};

/// A live pose-stream subscription; destroying it unsubscribes (waits for a running callback).
class PoseSubscription {
 public:
  virtual ~PoseSubscription() = default;
  /// Samples delivered so far.
  virtual std::uint64_t received() const = 0;
};

/// The writer QoS of a Broadcaster. The default is tf2_ros's TransformBroadcaster: RELIABLE,
/// VOLATILE, KEEP_LAST 100, so a reader that falls behind loses the oldest unacknowledged samples.
struct BroadcasterQos {
  /// KEEP_LAST depth; 0 = KEEP_ALL, where a reader that falls behind flow-controls the writer
  /// instead (a send blocks, up to max_blocking) and nothing is lost.
  int history_depth = 100;
  /// How long a send may block on a full history before it fails with a DdsError.
  std::chrono::milliseconds max_blocking{1000};
};

/// Publishes dynamic transforms on framegraph/tf, like tf2_ros::TransformBroadcaster.
/// Thread-safe. Uses the client's participant (keep the Client alive longer).
class Broadcaster {
 public:
  /// Throws std::invalid_argument on a negative depth or blocking time, transport::DdsError when
  /// the writer cannot be created.
  explicit Broadcaster(Client& client, std::string authority = "broadcaster", BroadcasterQos qos = {});
  ~Broadcaster();
  Broadcaster(const Broadcaster&) = delete;
  Broadcaster& operator=(const Broadcaster&) = delete;
  /// One sample carrying all `transforms` (X_PC each). Throws transport::DdsError on failure.
  void SendTransforms(const std::vector<core::SetRequest>& transforms);
  void SendTransform(const std::string& parent, const std::string& child, core::TimePoint stamp,
                     const core::RigidTransform& X_PC);
  bool Matched() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// Publishes static transforms on framegraph/tf_static, like tf2_ros::StaticTransformBroadcaster:
/// it keeps the full set (one entry per child) and republishes all of it on every change, on a
/// RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 writer, so late joiners (a server started later) get it.
class StaticBroadcaster {
 public:
  explicit StaticBroadcaster(Client& client, std::string authority = "static_broadcaster");
  ~StaticBroadcaster();
  StaticBroadcaster(const StaticBroadcaster&) = delete;
  StaticBroadcaster& operator=(const StaticBroadcaster&) = delete;
  void SendTransforms(const std::vector<core::SetRequest>& transforms);
  void SendTransform(const std::string& parent, const std::string& child, const core::RigidTransform& X_PC);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// A SetRequest from a RigidTransform (the quaternion carried as is).
core::SetRequest MakeSet(const std::string& parent, const std::string& child, core::TimePoint stamp,
                         const core::RigidTransform& X_PC, bool is_static);

}  // namespace framegraph
