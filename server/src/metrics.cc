#include "framegraph/server/metrics.h"

#include <cinttypes>
#include <cstdio>
#include <vector>

#ifndef FRAMEGRAPH_VERSION
#error "FRAMEGRAPH_VERSION must be defined (server/CMakeLists.txt passes the project version)"
#endif

namespace framegraph::server {
namespace {

/// One op of every kind, in kind order: OpKindName takes each kind's name from core::OpName of
/// its op, so the metrics spell op names exactly as the contract does (the unit test checks that
/// OpKindOf maps each back to its index).
const std::array<core::ServiceOp, kOpKinds - 1>& OneOpOfEachKind() {
  static const std::array<core::ServiceOp, kOpKinds - 1> ops = {
      core::ServiceOp(core::Request(core::SetRequest{})),
      core::ServiceOp(core::Request(core::LookupRequest{})),
      core::ServiceOp(core::Request(core::CanTransformRequest{})),
      core::ServiceOp(core::Request(core::TransformPointRequest{})),
      core::ServiceOp(core::Request(core::TransformPointRequest{{}, core::PoseInput{}})),
      core::ServiceOp(core::Request(core::FramesRequest{})),
      core::ServiceOp(core::Request(core::ConvertRequest{})),
      core::ServiceOp(core::WaitOp{}),
      core::ServiceOp(core::GraphOp{}),
      core::ServiceOp(core::CreateStreamOp{}),
      core::ServiceOp(core::DeleteStreamOp{}),
      core::ServiceOp(core::StatsOp{}),
      core::ServiceOp(core::PingOp{}),
      core::ServiceOp(core::Request(core::ComposeRequest{})),
      core::ServiceOp(core::Request(core::InverseRequest{})),
      core::ServiceOp(core::Request(core::ApplyRequest{})),
      core::ServiceOp(core::Request(core::SlerpRequest{})),
      core::ServiceOp(core::Request(core::AngleRequest{})),
      core::ServiceOp(core::Request(core::MeanRequest{})),
      core::ServiceOp(core::Request(core::InterpolateRequest{})),
  };
  return ops;
}

/// Escapes a label value as the exposition format asks: backslash, double quote and newline.
std::string LabelValue(std::string_view v) {
  std::string out;
  out.reserve(v.size());
  for (char c : v) {
    if (c == '\\' || c == '"') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

class Writer {
 public:
  void Family(const char* name, const char* type, const char* help) {
    out_ += "# HELP ";
    out_ += name;
    out_ += ' ';
    out_ += help;
    out_ += "\n# TYPE ";
    out_ += name;
    out_ += ' ';
    out_ += type;
    out_ += '\n';
  }
  /// `labels` is the text between the braces, already escaped ("" for none).
  void Sample(std::string_view name, std::string_view labels, std::uint64_t value) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%" PRIu64, value);
    Line(name, labels, buf);
  }
  void Sample(std::string_view name, std::string_view labels, double value) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", value);
    Line(name, labels, buf);
  }
  /// A family of one unlabelled sample.
  void Single(const char* name, const char* type, const char* help, std::uint64_t value) {
    Family(name, type, help);
    Sample(name, "", value);
  }
  std::string Take() { return std::move(out_); }

 private:
  void Line(std::string_view name, std::string_view labels, const char* value) {
    out_ += name;
    if (!labels.empty()) {
      out_ += '{';
      out_ += labels;
      out_ += '}';
    }
    out_ += ' ';
    out_ += value;
    out_ += '\n';
  }
  std::string out_;
};

}  // namespace

OpKind OpKindOf(const core::ServiceOp& op) {
  // Overloads, not the variant's index: a new op kind fails to compile here until it has a kind.
  struct RequestKind {
    OpKind operator()(const core::SetRequest&) const { return 0; }
    OpKind operator()(const core::LookupRequest&) const { return 1; }
    OpKind operator()(const core::CanTransformRequest&) const { return 2; }
    OpKind operator()(const core::TransformPointRequest& r) const {
      return std::holds_alternative<core::PoseInput>(r.input) ? 4 : 3;
    }
    OpKind operator()(const core::FramesRequest&) const { return 5; }
    OpKind operator()(const core::ConvertRequest&) const { return 6; }
    // Rotations and poses share a kind where they share an op name (compose, inverse), so each
    // name is one label set.
    OpKind operator()(const core::ComposeRequest&) const { return 13; }
    OpKind operator()(const core::ComposePosesRequest&) const { return 13; }
    OpKind operator()(const core::InverseRequest&) const { return 14; }
    OpKind operator()(const core::InversePoseRequest&) const { return 14; }
    OpKind operator()(const core::ApplyRequest&) const { return 15; }
    OpKind operator()(const core::SlerpRequest&) const { return 16; }
    OpKind operator()(const core::AngleRequest&) const { return 17; }
    OpKind operator()(const core::MeanRequest&) const { return 18; }
    OpKind operator()(const core::InterpolateRequest&) const { return 19; }
  };
  struct Kind {
    OpKind operator()(const core::Request& r) const { return std::visit(RequestKind{}, r); }
    OpKind operator()(const core::WaitOp&) const { return 7; }
    OpKind operator()(const core::GraphOp&) const { return 8; }
    OpKind operator()(const core::CreateStreamOp&) const { return 9; }
    OpKind operator()(const core::DeleteStreamOp&) const { return 10; }
    OpKind operator()(const core::StatsOp&) const { return 11; }
    OpKind operator()(const core::PingOp&) const { return 12; }
  };
  static_assert(kUnknownOp == 20, "one kind per op name above, then unknown");
  return std::visit(Kind{}, op);
}

std::string_view OpKindName(OpKind kind) {
  if (kind >= kUnknownOp) return "unknown";
  return core::OpName(OneOpOfEachKind()[kind]);
}

std::size_t ResultCodeOf(const core::ServiceResult& result) {
  const core::Error* e = core::ErrorOf(result);
  if (e == nullptr) return 0;
  const auto code = static_cast<std::size_t>(e->code) + 1;
  return code < kResultCodes ? code : kResultCodes - 1;
}

std::string_view ResultCodeName(std::size_t code) {
  if (code == 0) return "ok";
  return core::ToString(static_cast<core::ErrorCode>(code - 1));
}

std::uint64_t RequestMetrics::errors() const {
  std::uint64_t n = 0;
  for (std::size_t k = 0; k < kOpKinds; ++k) {
    for (std::size_t c = 1; c < kResultCodes; ++c) n += results(static_cast<OpKind>(k), c);
  }
  return n;
}

std::string_view ServerVersion() { return FRAMEGRAPH_VERSION; }

std::string PrometheusText(const RequestMetrics& requests, const MetricsGauges& g) {
  Writer w;
  w.Family("framegraph_server_info", "gauge", "Identity of this replica: its DDS participant GUID, domain and version.");
  w.Sample("framegraph_server_info",
           "server_id=\"" + LabelValue(g.server_id) + "\",domain=\"" + std::to_string(g.domain) + "\",version=\"" +
               LabelValue(ServerVersion()) + "\"",
           std::uint64_t{1});

  w.Family("framegraph_requests_total", "counter",
           "Ops answered, one per op (a batch of N ops counts N), by op and result code (ok or the error code). "
           "op=\"unknown\": an op that could not be decoded, or a request with no ops or too many.");
  for (std::size_t k = 0; k < kOpKinds; ++k) {
    const auto kind = static_cast<OpKind>(k);
    const std::string op = "op=\"" + std::string(OpKindName(kind)) + "\",code=\"";
    for (std::size_t c = 0; c < kResultCodes; ++c) {
      w.Sample("framegraph_requests_total", op + std::string(ResultCodeName(c)) + "\"", requests.results(kind, c));
    }
  }

  w.Family("framegraph_request_duration_seconds", "histogram",
           "Time from a request's receipt to its reply handed to DDS, one observation per request "
           "(wait_for_transform excluded: its time is the wait the client asked for).");
  std::uint64_t cumulative = 0;
  char le[32];
  for (std::size_t i = 0; i < RequestMetrics::kBucketBoundsNs.size(); ++i) {
    cumulative += requests.bucket(i);
    std::snprintf(le, sizeof le, "le=\"%g\"", static_cast<double>(RequestMetrics::kBucketBoundsNs[i]) * 1e-9);
    w.Sample("framegraph_request_duration_seconds_bucket", le, cumulative);
  }
  cumulative += requests.bucket(RequestMetrics::kBucketBoundsNs.size());
  w.Sample("framegraph_request_duration_seconds_bucket", "le=\"+Inf\"", cumulative);
  w.Sample("framegraph_request_duration_seconds_sum", "", static_cast<double>(requests.duration_sum_ns()) * 1e-9);
  w.Sample("framegraph_request_duration_seconds_count", "", cumulative);

  w.Single("framegraph_requests_received_total", "counter",
           "Request samples received from verified clients (a batch is one request).", g.requests_received);
  w.Single("framegraph_requests_refused_total", "counter",
           "Requests refused or dropped before they ran: unverified client ids, busy queues, caps.",
           g.requests_refused_by_channel + g.requests_busy);
  w.Single("framegraph_replies_dropped_total", "counter",
           "Replies dropped because their client had gone, stayed unmatched too long, or was over its cap.",
           g.replies_dropped);
  w.Single("framegraph_reply_writers", "gauge",
           "Reply writers the server holds: one per reply-partition bucket in use, at most 256, never one per client.",
           g.reply_writers);

  w.Single("framegraph_transforms_ingested_total", "counter",
           "Transforms taken into the graph from the transform topics (framegraph/tf, ROS 2 rt/tf and their statics).",
           g.transforms_ingested);
  w.Family("framegraph_transforms_dropped_total", "counter",
           "Transforms from the topics that were not taken, by reason: invalid (the graph refused it), "
           "future (stamped too far ahead of the wall clock), oversize (in a sample over the size cap).");
  w.Sample("framegraph_transforms_dropped_total", "reason=\"invalid\"", g.dropped_invalid);
  w.Sample("framegraph_transforms_dropped_total", "reason=\"future\"", g.dropped_future);
  w.Sample("framegraph_transforms_dropped_total", "reason=\"oversize\"", g.dropped_oversize);

  w.Single("framegraph_pose_stream_samples_total", "counter", "Samples published by the pose streams.",
           g.pose_samples);
  w.Single("framegraph_pose_stream_failures_total", "counter", "Pose stream evaluations whose lookup failed.",
           g.pose_failures);

  w.Single("framegraph_shm_segment_bytes", "gauge",
           "Size of the shared-memory segment same-host clients read (0: none; sharedMemory.enabled).", g.shm_bytes);
  w.Single("framegraph_shm_frames_refused_total", "counter",
           "Frames the shared-memory segment had no slot for (sharedMemory.maxFrames): from the first, clients "
           "read over DDS.",
           g.shm_frames_refused);
  w.Single("framegraph_shm_history_truncated_total", "counter",
           "Samples dropped from full shared-memory rings (sharedMemory.history): older lookups go over DDS.",
           g.shm_history_truncations);

  w.Single("framegraph_frames", "gauge", "Frames in the graph.", g.frames);
  w.Single("framegraph_clients", "gauge", "Clients the server keeps reply state (a DDS reply writer) for.", g.clients);
  w.Single("framegraph_pose_streams", "gauge", "Pose streams defined.", g.pose_streams);
  w.Single("framegraph_parked_replies", "gauge",
           "Replies parked until their client's reply writer has matched its reader.", g.parked_replies);
  w.Single("framegraph_unverified_requests", "gauge",
           "Requests waiting for their client's reply reader to be discovered.", g.unverified_requests);
  w.Single("framegraph_pending_waits", "gauge", "wait_for_transform requests pending.", g.pending_waits);
  w.Single("framegraph_queued_ops", "gauge", "Ops queued for the worker threads.", g.queued_ops);
  return w.Take();
}

}  // namespace framegraph::server
