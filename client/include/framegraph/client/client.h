#pragma once

// framegraph::client::Client — the C++ client of framegraphd over Cyclone DDS.
//
// Vocabulary (tf2's, at the edge): Lookup(target = A, source = B) returns X_AB, frame B's pose in
// frame A, which maps points measured in B into A. Times are core::TimePoint (ns since the epoch);
// core::kTimeZero means "latest available".
//
// Errors: every call returns core::Result / core::Reply; nothing throws after construction.
//  - A call that gets no reply in time returns core::ErrorCode::kTimeout with a message that says
//    so; this is also what calls in flight get when the server goes away. A call that could not
//    even find a server says so, and names the likely causes.
//  - A value the DDS wire cannot carry (a stamp outside int32 seconds, a NUL byte in a name) is
//    refused before sending with kInvalidArgument naming the field, in the op's place.
//  - A reply that does not answer its call (wrong number of results, a result of another op) is
//    refused: those results become kParse errors that say so.
// After a server restart the client reconnects by itself (DDS rediscovery): later calls just work.
//
// Thread-safety: every method may be called concurrently from any number of threads.
// Completion callbacks of the callback-style async calls run on Cyclone's receive thread (the
// one that delivered the reply), or on the client's own executor thread (a timeout, a call that
// could not be sent): keep them short. Starting another callback-style call from a completion is
// fine; that is how a caller keeps requests in flight without a thread of its own. A synchronous
// call from a completion is refused (kInvalidArgument): its reply would need the very thread it
// blocks. Never destroy a Client from one of its own callbacks.
//
// Objects made from a Client (PoseSubscription, Broadcaster, StaticBroadcaster,
// TransformSubscription) use its DDS participant: destroy them before the Client.

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "framegraph/client/pose_subscription.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/service.h"
#include "framegraph/core/time.h"

namespace framegraph::client {

namespace internal {
struct ClientAccess;  // client/src/client_access.h: the participant, for the library's own objects
}

/// Where a client's read-only calls go (docs/shared-memory.md).
enum class Via {
  /// The server's shared-memory segment when one is live on this host, else DDS.
  kAuto,
  /// Only the segment: a read it cannot answer is an error (kInvalidArgument saying why), never
  /// sent over DDS. Sets, waits and the service's own ops still go over DDS.
  kShm,
  /// Only DDS.
  kDds,
};
/// "auto", "shm", "dds".
std::string_view ToString(Via via);
std::optional<Via> ParseVia(std::string_view text);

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
  /// Replicas (docs/service.md, "Replicas"): a call that may safely be repeated and has had no
  /// reply for this long (or 8 recent round trips, if longer) is re-sent, with the same sequence
  /// number, to another replica, which then gets the calls that follow. It bounds what a caller
  /// sees when its replica dies: about this delay plus one round trip. With one replica, nothing
  /// is re-sent.
  std::chrono::milliseconds failover_delay{100};
  /// Hedged requests (docs/reliability.md): each call that is safe to repeat and quick (not a
  /// set, not a wait) is sent to a second connected replica as well, with the same sequence
  /// number; the first reply wins and the other is counted late. A replica that stalls then
  /// costs no failover_delay, at the price of every request's server CPU twice (a call already
  /// answered when its first write returns gets no copy). Off by default;
  /// with one replica it changes nothing.
  bool hedge = false;
  /// Read-only calls (lookup, can_transform, transform_point/pose, frames, the algebra, and
  /// batches of only those) through the server's shared-memory segment when on the same host:
  /// see Via. Answered from memory, they give the replies the service gives.
  Via via = Via::kAuto;
  /// The server's shared_memory.instance.
  std::string shm_instance = "default";
  /// A segment whose heartbeat is older than this is stale: its server is gone or hung.
  std::chrono::milliseconds shm_stale_after{1000};
};

/// A client's id on the wire: the GUID of its reply reader, as two big-endian halves (the
/// request header's client_hi / client_lo). Replies to it go to partition
/// "framegraph.reply." + the first 24 hex digits of ToString() (docs/service.md).
struct ClientId {
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
  /// 32 lowercase hex digits, hi first.
  std::string ToString() const;
  friend bool operator==(const ClientId&, const ClientId&) = default;
};

class Client {
 public:
  using Duration = std::chrono::nanoseconds;
  using StampedResult = core::Result<core::StampedTransform>;
  /// Completion of a callback-style async call; called exactly once, never from inside the call
  /// that started it (except for a call started while the Client is being destroyed, which
  /// completes at once with kTimeout "client destroyed").
  using ResultsCallback = std::function<void(std::vector<core::ServiceResult>)>;

  /// Creates the client's own DDS participant and endpoints. Throws std::runtime_error (a
  /// transport::DdsError) when DDS cannot start (bad Cyclone configuration, no domain).
  explicit Client(ClientOptions options = {});
  /// Fails what is still pending with kTimeout "client destroyed" and joins the client's thread.
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// Waits up to `timeout` until a server answers a ping. The error says why none did, naming
  /// the likely causes (no server, another domain, the network configuration, DDS Security).
  core::Status Ping(Duration timeout);
  /// Ping(timeout).ok().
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
  /// Many requests in one round trip, answered in order (at most 4096, transport::kMaxBatchOps).
  /// On a timeout every reply is the timeout Error; a request the wire cannot carry gets its
  /// error in its place and the others are answered.
  std::vector<core::Reply> Batch(const std::vector<core::Request>& requests, Duration timeout);

  /// Pose streams on the server (rate_hz 0 = on every change).
  core::Status CreatePoseStream(const std::string& name, const std::string& target, const std::string& source,
                                double rate_hz, Duration timeout);
  core::Status DeletePoseStream(const std::string& name, Duration timeout);
  /// Calls `callback` for each sample of stream `name` (the last one first, if any), on a Cyclone
  /// thread. Drop the returned object to unsubscribe. Throws std::runtime_error if DDS fails.
  std::unique_ptr<PoseSubscription> SubscribePose(const std::string& name,
                                                  std::function<void(const PoseUpdate&)> callback);

  /// The lowest-level call: ops out, results back, one per op, in order. Never throws.
  std::vector<core::ServiceResult> Call(std::vector<core::ServiceOp> ops, Duration timeout);
  std::future<std::vector<core::ServiceResult>> CallAsync(std::vector<core::ServiceOp> ops, Duration timeout);
  /// The same, completing through `done`: no thread blocks, and `done` may start the next call.
  void CallAsync(std::vector<core::ServiceOp> ops, Duration timeout, ResultsCallback done);

  /// This client's id on the wire.
  ClientId id() const;
  /// Replies taken that were addressed to another client: 0 thanks to the reader-side filter.
  std::uint64_t foreign_replies() const;
  /// Replies that arrived after their call had ended (timed out).
  std::uint64_t late_replies() const;
  /// Replies refused because they did not answer their call (see the header comment).
  std::uint64_t mismatched_replies() const;
  /// Request writes that Cyclone throttled (too much unacknowledged data) and that were retried.
  std::uint64_t throttled_sends() const;
  /// Requests re-sent to another replica (ClientOptions::failover_delay).
  std::uint64_t failovers() const;
  /// Requests also sent to a second replica (ClientOptions::hedge).
  std::uint64_t hedged() const;
  /// Requests written now and not yet answered or ended, over all replicas, a hedged copy counted
  /// on its own (each holds a place in its replica's window of 62). 0 whenever no call is in flight.
  int requests_in_flight() const;
  /// Calls answered from the shared-memory segment, and segments mapped (one per generation).
  std::uint64_t shm_answered() const;
  std::uint64_t shm_mappings() const;
  /// Why the latest read-only call that went over DDS (or failed, with Via::kShm) was not
  /// answered from shared memory.
  std::string shm_why_not() const;
  /// The replica this client's calls go to now: its participant's GUID prefix, 24 hex digits (as
  /// in its request partition "framegraph.server.<24>", and the first 24 of its stats server_id);
  /// "" before one is chosen.
  std::string server() const;
  /// The replicas this client has discovered and can send to now (their request readers matched
  /// its writers), as GUID prefixes like server(). A replica killed with -9 stays listed until
  /// its lease ends.
  std::vector<std::string> replicas() const;
  const ClientOptions& options() const { return options_; }

 private:
  friend struct internal::ClientAccess;
  class Impl;
  ClientOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace framegraph::client
