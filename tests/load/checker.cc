#include "checker.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "framegraph/core/requests.h"

namespace framegraph::load {

void Counts::Add(const Counts& o) {
  requests += o.requests;
  ops += o.ops;
  ok += o.ok;
  wrong += o.wrong;
  errors += o.errors;
  timeouts += o.timeouts;
  foreign += o.foreign;
  late += o.late;
  throttled += o.throttled;
  behind += o.behind;
  connect_failures += o.connect_failures;
  if (o.first_send_ns != 0 && (first_send_ns == 0 || o.first_send_ns < first_send_ns)) first_send_ns = o.first_send_ns;
  last_reply_ns = std::max(last_reply_ns, o.last_reply_ns);
}

void ClientResult::Merge(const ClientResult& o, std::size_t max_failures) {
  counts.Add(o.counts);
  latency_ns.insert(latency_ns.end(), o.latency_ns.begin(), o.latency_ns.end());
  for (const auto& w : o.samples_of_failures) {
    if (samples_of_failures.size() < max_failures) samples_of_failures.push_back(w);
  }
}

// ---- requests ---------------------------------------------------------------------------------
RequestMaker::RequestMaker(Mix mix, int batch_size, std::int64_t period_ns, const Trajectory& traj, std::uint64_t seed)
    : mix_(mix), batch_size_(batch_size), period_ns_(period_ns), traj_(traj), rng_(seed) {}

void RequestMaker::Make(std::int64_t now_ns, std::vector<core::ServiceOp>* ops, std::vector<Expectation>* ex) {
  ops->clear();
  ex->clear();
  switch (mix_) {
    case Mix::kLookup: Add(OpKind::kLookupLatest, now_ns, ops, ex); return;
    case Mix::kLookupInterp: Add(OpKind::kLookupAt, now_ns, ops, ex); return;
    case Mix::kConvert: Add(OpKind::kConvert, now_ns, ops, ex); return;
    case Mix::kBatch:
      for (int i = 0; i < batch_size_; ++i) Add(i % 2 == 0 ? OpKind::kLookupLatest : OpKind::kLookupAt, now_ns, ops, ex);
      return;
    case Mix::kMixed: {
      // 40 % latest, 30 % interpolated, 10 % batches, 10 % conversions, 10 % point transforms.
      const int r = Uniform(0, 99);
      if (r >= 70 && r < 80) {
        for (int i = 0; i < batch_size_; ++i) {
          Add(i % 2 == 0 ? OpKind::kLookupLatest : OpKind::kLookupAt, now_ns, ops, ex);
        }
      } else {
        Add(r < 40 ? OpKind::kLookupLatest : r < 70 ? OpKind::kLookupAt : r < 90 ? OpKind::kConvert : OpKind::kPoint,
            now_ns, ops, ex);
      }
      return;
    }
  }
}

void RequestMaker::PickPair(Expectation* e) {
  e->source = Uniform(0, traj_.frames() - 1);
  e->target = Uniform(0, 4) == 0 ? -1 : Uniform(0, traj_.frames() - 1);
  if (e->target == e->source) e->target = -1;
}

void RequestMaker::Add(OpKind kind, std::int64_t now_ns, std::vector<core::ServiceOp>* ops,
                       std::vector<Expectation>* ex) {
  const auto query = [](const Expectation& e, core::TimePoint t) {
    return core::TransformQuery{Trajectory::Name(e.target), Trajectory::Name(e.source), t, std::nullopt};
  };
  Expectation e;
  switch (kind) {
    case OpKind::kLookupLatest:
      e.kind = Expectation::kLatest;
      PickPair(&e);
      ops->emplace_back(core::Request(core::LookupRequest{query(e, core::kTimeZero)}));
      break;
    case OpKind::kLookupAt:
    case OpKind::kPoint: {
      PickPair(&e);
      const std::int64_t lo = std::max(now_ns - 2'000'000'000, traj_.t0_ns() + period_ns_);
      const std::int64_t hi = std::max(lo + 1, now_ns - 500'000'000);
      e.t_ns = lo + static_cast<std::int64_t>(UniformReal(0, 1) * static_cast<double>(hi - lo));
      if (kind == OpKind::kPoint) {
        e.kind = Expectation::kPoint;
        e.p_SQ = Eigen::Vector3d(UniformReal(-1, 1), UniformReal(-1, 1), UniformReal(-1, 1));
        ops->emplace_back(core::Request(
            core::TransformPointRequest{query(e, core::FromNanoseconds(e.t_ns)), Eigen::Vector3d(e.p_SQ)}));
      } else {
        e.kind = Expectation::kAt;
        ops->emplace_back(core::Request(core::LookupRequest{query(e, core::FromNanoseconds(e.t_ns))}));
      }
      break;
    }
    case OpKind::kConvert: {  // roll-pitch-yaw -> quaternion, checked against Eigen's own composition
      e.kind = Expectation::kConvert;
      const double roll = UniformReal(-3, 3), pitch = UniformReal(-1.5, 1.5), yaw = UniformReal(-3, 3);
      e.q_expected = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
      core::ConvertRequest c;
      c.from = core::RpyRep{roll, pitch, yaw, false};
      c.to = core::RotationKind::kQuaternion;
      ops->emplace_back(core::Request(c));
      break;
    }
  }
  ex->push_back(e);
}

// ---- checks -----------------------------------------------------------------------------------
namespace {
std::string Describe(const Expectation& e) {
  return Trajectory::Name(e.target) + " <- " + Trajectory::Name(e.source) + " t=" + std::to_string(e.t_ns);
}

/// The stamp (ns) a future-extrapolation message names as its latest data ("... but the latest
/// data is at time S.UUUUUU, when ..."; core::FormatSeconds, microseconds), if it names one.
std::optional<std::int64_t> LatestDataStamp(const std::string& message) {
  static constexpr std::string_view kLead = "but the latest data is at time ";
  const std::size_t at = message.find(kLead);
  if (at == std::string::npos) return std::nullopt;
  std::size_t i = at + kLead.size();
  std::int64_t secs = 0;
  std::size_t digits = 0;
  for (; i < message.size() && message[i] >= '0' && message[i] <= '9' && digits < 12; ++i, ++digits) {
    secs = secs * 10 + (message[i] - '0');
  }
  if (digits == 0 || i + 7 > message.size() || message[i] != '.') return std::nullopt;
  std::int64_t micros = 0;
  for (std::size_t k = 1; k <= 6; ++k) {
    const char d = message[i + k];
    if (d < '0' || d > '9') return std::nullopt;
    micros = micros * 10 + (d - '0');
  }
  return secs * 1'000'000'000 + micros * 1'000;
}
}  // namespace

Verdict Check(const Trajectory& traj, std::int64_t period_ns, const Expectation& e, const core::Reply& reply,
              std::string* why) {
  if (const auto* err = std::get_if<core::Error>(&reply)) {
    *why = Describe(e) + ": " + std::string(core::ToString(err->code)) + ": " + err->message;
    if (err->code == core::ErrorCode::kTimeout) return Verdict::kTimeout;
    // Asked past the data the publisher has sent so far (Counts::behind): right if the latest
    // data the server names is a published stamp before the asked time.
    if (err->code == core::ErrorCode::kExtrapolation && err->extrapolation == core::ExtrapolationKind::kFuture &&
        (e.kind == Expectation::kAt || e.kind == Expectation::kPoint)) {
      const std::optional<std::int64_t> latest = LatestDataStamp(err->message);
      if (latest && *latest >= traj.t0_ns() && (*latest - traj.t0_ns()) % period_ns == 0 && *latest < e.t_ns) {
        return Verdict::kBehind;
      }
    }
    return Verdict::kError;
  }
  switch (e.kind) {
    case Expectation::kLatest:
    case Expectation::kAt: {
      const auto* l = std::get_if<core::LookupReply>(&reply);
      if (l == nullptr) break;
      const std::int64_t s = core::ToNanoseconds(l->transform.stamp);
      if (e.kind == Expectation::kAt && s != e.t_ns) {
        *why = Describe(e) + ": stamp " + std::to_string(s);
        return Verdict::kWrong;
      }
      // Latest: the resolved stamp must be one the publisher used (its grid).
      if (e.kind == Expectation::kLatest && (s < traj.t0_ns() || (s - traj.t0_ns()) % period_ns != 0)) {
        *why = Describe(e) + ": latest stamp " + std::to_string(s) + " is not a published stamp";
        return Verdict::kWrong;
      }
      const double d = Trajectory::Distance(l->transform.X_target_source, traj.Expected(e.target, e.source, s));
      if (!(d <= kTolerance)) {
        *why = Describe(e) + ": off by " + std::to_string(d);
        return Verdict::kWrong;
      }
      return Verdict::kOk;
    }
    case Expectation::kPoint: {
      const auto* p = std::get_if<core::TransformPointReply>(&reply);
      if (p == nullptr) break;
      const auto* v = std::get_if<Eigen::Vector3d>(&p->output);
      if (v == nullptr) break;
      const Eigen::Vector3d expected = traj.Expected(e.target, e.source, e.t_ns) * e.p_SQ;
      if (!((*v - expected).norm() <= kTolerance) || core::ToNanoseconds(p->stamp) != e.t_ns) {
        *why = Describe(e) + ": point off by " + std::to_string((*v - expected).norm());
        return Verdict::kWrong;
      }
      return Verdict::kOk;
    }
    case Expectation::kConvert: {
      const auto* c = std::get_if<core::ConvertReply>(&reply);
      if (c == nullptr) break;
      const auto* q = std::get_if<core::QuaternionRep>(&c->result);
      if (q == nullptr) break;
      const Eigen::Quaterniond got(q->q.w, q->q.x, q->q.y, q->q.z);
      const double d = got.angularDistance(e.q_expected) + std::abs(got.norm() - 1.0);
      if (!(d <= kTolerance)) {
        *why = "convert: off by " + std::to_string(d);
        return Verdict::kWrong;
      }
      return Verdict::kOk;
    }
  }
  *why = Describe(e) + ": unexpected reply type";
  return Verdict::kWrong;
}

void Record(const Trajectory& traj, std::int64_t period_ns, const std::vector<Expectation>& ex,
            const std::vector<core::ServiceResult>& results, std::int64_t t_send, std::int64_t t_reply,
            ClientResult* out) {
  Counts& c = out->counts;
  const std::size_t n_ops = ex.size();
  if (c.first_send_ns == 0 || t_send < c.first_send_ns) c.first_send_ns = t_send;
  c.last_reply_ns = std::max(c.last_reply_ns, t_reply);
  ++c.requests;
  c.ops += n_ops;
  const std::int64_t latency = std::clamp<std::int64_t>(t_reply - t_send, 0, std::numeric_limits<std::uint32_t>::max());
  out->latency_ns.push_back(static_cast<std::uint32_t>(latency));
  Verdict worst = Verdict::kOk;
  std::string why;
  if (results.size() != n_ops) {
    // The client answers a whole request with one Error when it gets no reply in time.
    const bool timed_out = results.size() == 1 && std::holds_alternative<core::Error>(core::AsReply(results[0])) &&
                           std::get<core::Error>(core::AsReply(results[0])).code == core::ErrorCode::kTimeout;
    worst = timed_out ? Verdict::kTimeout : Verdict::kWrong;
    why = "reply holds " + std::to_string(results.size()) + " results for " + std::to_string(n_ops) + " ops";
  } else {
    for (std::size_t i = 0; i < n_ops; ++i) {
      std::string w;
      const Verdict v = Check(traj, period_ns, ex[i], core::AsReply(results[i]), &w);
      if (static_cast<int>(v) > static_cast<int>(worst)) {
        worst = v;
        why = std::move(w);
      }
    }
  }
  // A request whose ops disagree is counted once, by its worst verdict (wrong < error < timeout).
  switch (worst) {
    case Verdict::kOk: ++c.ok; break;
    case Verdict::kBehind: ++c.behind; break;
    case Verdict::kWrong: ++c.wrong; break;
    case Verdict::kError: ++c.errors; break;
    case Verdict::kTimeout: ++c.timeouts; break;
  }
  if (worst != Verdict::kOk && worst != Verdict::kBehind && out->samples_of_failures.size() < ClientResult::kMaxFailureSamples) {
    out->samples_of_failures.push_back(why);
  }
}

// ---- the server's counters --------------------------------------------------------------------
std::optional<std::uint64_t> CounterDelta(std::uint64_t before, std::uint64_t after) {
  if (after < before) return std::nullopt;
  return after - before;
}

TransformAccount AccountTransforms(std::uint64_t sent, const ServerCounters& before, const ServerCounters& after) {
  TransformAccount a;
  const auto received = CounterDelta(before.transforms_total, after.transforms_total);
  const auto dropped = CounterDelta(before.dropped_samples, after.dropped_samples);
  if (before.server_id != after.server_id) {
    a.consistent = false;
    a.why = "the server changed during the run (id " + before.server_id + " before, " + after.server_id +
            " after): another framegraphd on this domain, or a restart";
  } else if (!received || !dropped) {
    a.consistent = false;
    a.why = "the server's counters went backwards (transforms " + std::to_string(before.transforms_total) + " -> " +
            std::to_string(after.transforms_total) + ", dropped " + std::to_string(before.dropped_samples) +
            " -> " + std::to_string(after.dropped_samples) + "): another framegraphd answered, or it restarted";
  }
  constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  if (!a.consistent) {
    a.lost = static_cast<std::int64_t>(std::min(sent, kMax));
    return a;
  }
  a.received = *received;
  a.dropped = *dropped;
  // Signed difference without overflow: every term is clamped into int64 first.
  const auto clamp = [&](std::uint64_t v) { return static_cast<std::int64_t>(std::min(v, kMax)); };
  const std::int64_t accounted = a.received > kMax - std::min(a.dropped, kMax) ? clamp(kMax)
                                                                                 : clamp(a.received + a.dropped);
  a.lost = clamp(sent) - accounted;  // both in [0, INT64_MAX]: cannot overflow
  return a;
}

}  // namespace framegraph::load
