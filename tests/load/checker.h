#pragma once

// The load generator's requests and the check of every reply against the analytic trajectory
// (trajectory.h) that the publisher streams into the server; the per-client counters; and the
// accounting of the server's transform counters. No DDS here: tests/load/load_test.cc unit-tests
// all of it.
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "framegraph/core/service.h"
#include "options.h"
#include "trajectory.h"

namespace framegraph::load {

/// What a client counted over one phase of a run.
struct Counts {
  std::uint64_t requests = 0;
  std::uint64_t ops = 0;
  std::uint64_t ok = 0;
  std::uint64_t wrong = 0;
  std::uint64_t errors = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t foreign = 0;  // replies addressed to another client (the client's filter dropped them)
  std::uint64_t late = 0;     // replies that came after their call had timed out
  std::uint64_t throttled = 0;  // request writes Cyclone throttled, retried by the client
  // Requests answered "extrapolation into the future" at a time the publisher had not reached
  // yet: clients ask at times derived from the wall clock, and a starved publisher (two suites
  // building at once on two cores) can fall further behind than the 0.5 s margin. The reply is
  // then right: Check() accepts it only when the latest data it names is a published stamp
  // before the asked time. Passed() allows up to half the requests (kMaxBehindFraction).
  std::uint64_t behind = 0;
  std::uint64_t connect_failures = 0;
  std::int64_t first_send_ns = 0;  // steady clock; 0 = nothing sent
  std::int64_t last_reply_ns = 0;
  void Add(const Counts& o);
};

/// One client's (or a worker's clients') outcome of one phase.
struct ClientResult {
  Counts counts;
  std::vector<std::uint32_t> latency_ns;  // one per request, saturating at ~4.29 s
  std::vector<std::string> samples_of_failures;  // at most kMaxFailureSamples
  static constexpr std::size_t kMaxFailureSamples = 5;
  /// Adds `o` into this (counts summed, samples appended, failure samples kept up to `max_failures`).
  void Merge(const ClientResult& o, std::size_t max_failures);
};

/// One op's expected answer.
struct Expectation {
  enum Kind { kLatest, kAt, kConvert, kPoint } kind = kLatest;
  int target = -1;  // trajectory frame index; -1 is the root
  int source = 0;
  std::int64_t t_ns = 0;
  Eigen::Quaterniond q_expected = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_SQ = Eigen::Vector3d::Zero();
};

/// Makes each client's request stream: a seeded, reproducible sequence of ops of the run's mix,
/// each with its expected answer.
class RequestMaker {
 public:
  RequestMaker(Mix mix, int batch_size, std::int64_t period_ns, const Trajectory& traj, std::uint64_t seed);

  /// Fills ops/expectations for one request. `now_ns` is the wall clock (ns since the epoch):
  /// interpolated lookups ask for a time between 2 s and 0.5 s before it, inside what the
  /// publisher has surely published, and never before its first sample.
  void Make(std::int64_t now_ns, std::vector<core::ServiceOp>* ops, std::vector<Expectation>* ex);

 private:
  enum class OpKind { kLookupLatest, kLookupAt, kPoint, kConvert };
  int Uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double UniformReal(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  void PickPair(Expectation* e);
  void Add(OpKind kind, std::int64_t now_ns, std::vector<core::ServiceOp>* ops, std::vector<Expectation>* ex);

  Mix mix_;
  int batch_size_;
  std::int64_t period_ns_;
  const Trajectory& traj_;
  std::mt19937_64 rng_;
};

enum class Verdict { kOk, kBehind, kWrong, kError, kTimeout };  // in rising severity

/// Translation (m) plus rotation (rad) a reply may be off by.
inline constexpr double kTolerance = 1e-6;

/// Checks one op's reply; on anything but kOk, `why` says what was wrong.
Verdict Check(const Trajectory& traj, std::int64_t period_ns, const Expectation& e, const core::Reply& reply,
              std::string* why);

/// Checks one request's results (one per op, in order) and counts the request in `out` by its
/// worst verdict, with its latency t_reply - t_send (steady ns).
void Record(const Trajectory& traj, std::int64_t period_ns, const std::vector<Expectation>& ex,
            const std::vector<core::ServiceResult>& results, std::int64_t t_send, std::int64_t t_reply,
            ClientResult* out);

/// The server counters the run compares before and after (from its Stats reply).
struct ServerCounters {
  std::string server_id;
  std::uint64_t transforms_total = 0;
  std::uint64_t dropped_samples = 0;
};

/// The transforms the publisher sent, against what the server counted over the run.
struct TransformAccount {
  std::uint64_t received = 0;
  std::uint64_t dropped = 0;
  /// sent - received - dropped; negative when the server counted more than this run sent (another
  /// publisher on the domain).
  std::int64_t lost = 0;
  /// False when the two readings cannot be compared: the server id changed or a counter went
  /// backwards (another framegraphd answered, or the server restarted). Then received and dropped
  /// are 0, lost is everything sent, and `why` says what happened.
  bool consistent = true;
  std::string why;
  /// Whether the server has accounted for everything sent (so waiting longer changes nothing).
  bool Settled(std::uint64_t sent) const { return !consistent || received + dropped >= sent; }
};
TransformAccount AccountTransforms(std::uint64_t sent, const ServerCounters& before, const ServerCounters& after);

/// after - before for a counter that only grows; nullopt when it went backwards.
std::optional<std::uint64_t> CounterDelta(std::uint64_t before, std::uint64_t after);

}  // namespace framegraph::load
