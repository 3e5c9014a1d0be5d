#pragma once

// The service's request/reply model: everything a client can ask of framegraphd and every answer
// it can get, independent of any transport. core::Request (requests.h) is the part that Execute()
// answers against a graph alone; the service adds waits, pose streams, the Graphviz text, stats and
// a ping, which need the server's own state.
//
// The DDS mapping of these types lives in transport/src/wire_mapping.cc (and only there); the
// server's dispatcher (server/src/dispatcher.h) gives them their meaning.

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/time.h"

namespace framegraph::core {

// ---------------------------------------------------------------------------------------------
// Ops.

/// Answered (as a lookup) once the lookup (target, source, time) is possible, or kTimeout after
/// `timeout`. No time travel.
struct WaitOp {
  TransformQuery query;
  Duration timeout{};
};
/// The frame tree as Graphviz text.
struct GraphOp {};
/// Publishes X_target_source on framegraph/pose under `name`, at rate_hz (> 0) or on every
/// change (0).
struct CreateStreamOp {
  std::string name;
  std::string target;
  std::string source;
  double rate_hz = 0;
};
struct DeleteStreamOp {
  std::string name;
};
struct StatsOp {};
/// No work: proves the request path (and finds a server).
struct PingOp {};

/// Everything a request can hold: a core request, or one of the service's own ops.
using ServiceOp = std::variant<Request, WaitOp, GraphOp, CreateStreamOp, DeleteStreamOp, StatsOp, PingOp>;

/// Only core requests may share a request with other ops; the service's own ops go alone.
inline bool IsBatchable(const ServiceOp& op) { return std::holds_alternative<Request>(op); }

/// Contract name of an op ("lookup", "wait_for_transform", "create_stream", ...).
std::string_view OpName(const ServiceOp& op);

// ---------------------------------------------------------------------------------------------
// Results.

/// The server's statistics (published on framegraph/stats and answered to the stats op).
struct StatsSnapshot {
  std::string server_id;
  TimePoint stamp{};
  std::uint64_t frames = 0;
  std::uint64_t transforms_total = 0;
  double transforms_per_s = 0;
  std::uint64_t requests_total = 0;
  double requests_per_s = 0;
  double reply_latency_p50_us = 0;
  double reply_latency_p99_us = 0;
  std::uint64_t errors = 0;
  std::uint64_t dropped_samples = 0;
  std::uint64_t pose_streams = 0;
  std::uint64_t pose_failures = 0;
  std::uint64_t parked_requests = 0;
  /// Clients the server keeps reply state for (each one DDS reply writer).
  std::uint64_t clients = 0;
  /// Requests refused or dropped before they ran: unverified client ids, busy queues, caps.
  std::uint64_t refused_requests = 0;
  /// Replies dropped because their client had gone.
  std::uint64_t dropped_replies = 0;
  /// wait_for_transform requests pending now.
  std::uint64_t pending_waits = 0;
  /// Reply writers (DDS entities) the server has: one per reply partition in use, at most 256.
  std::uint64_t reply_writers = 0;
};

struct GraphResult {
  std::string dot;  ///< Graphviz text
};
struct StatsResult {
  StatsSnapshot stats;
};
/// A pose stream was created or deleted.
struct StreamResult {};
struct PongResult {};

/// One op's outcome. Core requests and wait_for_transform answer with a core::Reply (whose first
/// alternative, Error, is also how every op reports a failure); the service's own ops answer with
/// their own type. A default-constructed result is an Error, never a silent success.
using ServiceResult = std::variant<Reply, GraphResult, StatsResult, StreamResult, PongResult>;

/// The Error of a failed result, or nullptr.
inline const Error* ErrorOf(const ServiceResult& result) {
  const auto* reply = std::get_if<Reply>(&result);
  return reply == nullptr ? nullptr : std::get_if<Error>(reply);
}
inline bool IsError(const ServiceResult& result) { return ErrorOf(result) != nullptr; }
/// The core::Reply a result carries (core requests, waits, every error). For the service's own
/// result types, which carry none, a kParse Error that says so.
const Reply& AsReply(const ServiceResult& result);

/// One sample of a pose stream: X_target_source at `stamp`. `seq` grows with the stamp and is the
/// same from every replica (server PoseStreams::SeqOf: ns from -2^31 s to the stamp).
struct PoseStreamSample {
  std::string stream;
  std::string target;
  std::string source;
  TimePoint stamp{};
  RigidTransform X_target_source;
  std::uint64_t seq = 0;
};

/// Whether `result` is a possible answer to `op`: its own result type or an Error. A client checks
/// this so that a reply meant for another op (a server bug, or a mix-up) is never taken as an
/// answer.
bool Answers(const ServiceOp& op, const ServiceResult& result);

}  // namespace framegraph::core
