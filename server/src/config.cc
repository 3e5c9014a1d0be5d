#include "framegraph/server/config.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unordered_set>

#include <google/protobuf/util/json_util.h>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/segment.h"
#include "framegraph/server/http_server.h"
#include "framegraph/transport/authenticated_subject.h"
#include "framegraph/transport/shm.h"

namespace framegraph::server {
namespace {

void CheckName(const std::string& value, const std::string& field) {
  core::Status s = core::ValidateFrameName(value);
  if (!s) throw std::invalid_argument(field + ": " + s.error().message);
}

void CheckFinite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw std::invalid_argument(field + " must be finite");
}

// Every bound states its range, so "workerThreads: 100000" or "statsPeriodMs: 0" stops start-up
// with a message instead of aborting later or being quietly replaced.
template <typename T>
void CheckRange(T v, T lo, T hi, const std::string& field, const std::string& unit = "") {
  if (!(v >= lo && v <= hi)) {
    std::ostringstream out;
    out << "config: " << field << " must be in [" << lo << ", " << hi << "]" << unit << ", got " << v;
    throw std::invalid_argument(out.str());
  }
}

}  // namespace

config::ServerConfig ParseConfig(const std::string& json) {
  config::ServerConfig cfg;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &cfg, options);
  if (!status.ok()) throw std::invalid_argument("config: " + std::string(status.message()));

  // A year bounds every duration: beyond it nanosecond arithmetic comes close to overflowing
  // (1e300 s once turned into a cache that kept only the latest sample).
  constexpr double kYearS = 365.0 * 24 * 3600;
  if (cfg.has_cache_time_s()) CheckRange(cfg.cache_time_s(), 1e-9, kYearS, "cache_time_s", " s");
  CheckRange(cfg.frame_expiry_s(), 0.0, kYearS, "frame_expiry_s", " s");
  if (cfg.has_stats_period_ms()) CheckRange<std::uint32_t>(cfg.stats_period_ms(), 100, 3600000, "stats_period_ms");
  if (cfg.has_worker_threads()) CheckRange<std::uint32_t>(cfg.worker_threads(), 1, 64, "worker_threads");
  if (cfg.has_worker_nice()) CheckRange<std::int32_t>(cfg.worker_nice(), 0, 19, "worker_nice");
  if (cfg.has_replica_discovery_ms()) {
    CheckRange<std::uint32_t>(cfg.replica_discovery_ms(), 0, 60000, "replica_discovery_ms");
  }
  if (cfg.has_replica_catch_up_ms()) {
    CheckRange<std::uint32_t>(cfg.replica_catch_up_ms(), 0, 600000, "replica_catch_up_ms");
  }
  const config::Limits& l = cfg.limits();
  if (l.has_max_frames()) CheckRange<std::uint32_t>(l.max_frames(), 1, 10000000, "limits.max_frames");
  if (l.has_max_frame_name_bytes()) {
    CheckRange<std::uint32_t>(l.max_frame_name_bytes(), 1, 65536, "limits.max_frame_name_bytes");
  }
  if (l.has_max_clients()) CheckRange<std::uint32_t>(l.max_clients(), 1, 100000, "limits.max_clients");
  if (l.has_max_pending_waits()) CheckRange<std::uint32_t>(l.max_pending_waits(), 0, 10000000, "limits.max_pending_waits");
  if (l.has_max_pending_waits_per_client()) {
    CheckRange<std::uint32_t>(l.max_pending_waits_per_client(), 0, 10000000, "limits.max_pending_waits_per_client");
  }
  if (l.has_max_wait_timeout_s()) CheckRange(l.max_wait_timeout_s(), 0.0, kYearS, "limits.max_wait_timeout_s", " s");
  if (l.has_max_queued_ops()) CheckRange<std::uint32_t>(l.max_queued_ops(), 1, 100000000, "limits.max_queued_ops");
  if (l.has_max_queued_ops_per_client()) {
    CheckRange<std::uint32_t>(l.max_queued_ops_per_client(), 1, 100000000, "limits.max_queued_ops_per_client");
  }
  if (l.has_max_reply_bytes()) {
    CheckRange<std::uint64_t>(l.max_reply_bytes(), 4096, std::uint64_t{1} << 31, "limits.max_reply_bytes");
  }
  if (l.has_max_pose_streams()) CheckRange<std::uint32_t>(l.max_pose_streams(), 0, 100000, "limits.max_pose_streams");
  if (l.has_future_stamp_tolerance_s()) {
    CheckRange(l.future_stamp_tolerance_s(), 0.0, kYearS, "limits.future_stamp_tolerance_s", " s");
  }
  if (cfg.has_domain_id() && cfg.domain_id() > 232) throw std::invalid_argument("config: domain_id must be <= 232");
  for (int i = 0; i < cfg.static_transforms_size(); ++i) {
    const auto& t = cfg.static_transforms(i);
    const std::string f = "config: static_transforms[" + std::to_string(i) + "]";
    CheckName(t.parent(), f + ".parent");
    CheckName(t.child(), f + ".child");
    CheckFinite(t.translation().x(), f + ".translation.x");
    CheckFinite(t.translation().y(), f + ".translation.y");
    CheckFinite(t.translation().z(), f + ".translation.z");
  }
  // "waitset" (a dedicated thread blocked on a WaitSet, one hand-off per request) was kept for
  // measurement only; it lost to the listener on every figure and went with the channel rebuild.
  if (!cfg.request_dispatch().empty() && cfg.request_dispatch() != "listener") {
    throw std::invalid_argument("config: request_dispatch must be \"listener\" (\"waitset\" was removed), got \"" +
                                cfg.request_dispatch() + "\"");
  }
  if (const auto& shm = cfg.shared_memory(); shm.enabled()) {
    if (auto name = transport::SegmentName(static_cast<int>(cfg.domain_id()), shm.instance().empty() ? "default" : shm.instance());
        !name) {
      throw std::invalid_argument("config: shared_memory.instance: " + name.error().message);
    }
    core::SegmentCapacity capacity;
    if (shm.has_max_frames()) capacity.max_frames = shm.max_frames();
    if (shm.has_history()) capacity.history = shm.history();
    if (auto bytes = core::SegmentBytes(capacity); !bytes) {
      throw std::invalid_argument("config: shared_memory: " + bytes.error().message);
    }
  }
  if (!cfg.http().listen().empty()) (void)ParseListenAddress(cfg.http().listen(), "config: http.listen");
  if (cfg.http().has_max_drawn_frames()) {
    CheckRange<std::uint32_t>(cfg.http().max_drawn_frames(), 1, 1000, "http.max_drawn_frames");
  }
  // The subjects are compared by the hash of their DER encoding (transport/authenticated_subject.h),
  // so one that cannot be parsed could never match: refused here rather than silently useless.
  constexpr int kMaxMutatingSubjects = 256;
  const auto& subjects = cfg.authorization().mutating_subjects();
  if (subjects.size() > kMaxMutatingSubjects) {
    throw std::invalid_argument("config: authorization.mutating_subjects holds " + std::to_string(subjects.size()) +
                                " subjects, more than " + std::to_string(kMaxMutatingSubjects));
  }
  std::unordered_set<std::string> seen_subjects;
  for (int i = 0; i < subjects.size(); ++i) {
    const std::string f = "config: authorization.mutating_subjects[" + std::to_string(i) + "]";
    if (subjects[i].empty()) throw std::invalid_argument(f + " must not be empty");
    if (const auto prefix = transport::SubjectGuidPrefix(subjects[i]); !prefix) {
      throw std::invalid_argument(f + ": " + prefix.error().message);
    }
    if (!seen_subjects.insert(subjects[i]).second) {
      throw std::invalid_argument(f + " '" + subjects[i] + "' is listed twice");
    }
  }
  std::unordered_set<std::string> names;
  for (int i = 0; i < cfg.pose_streams_size(); ++i) {
    const auto& s = cfg.pose_streams(i);
    const std::string f = "config: pose_streams[" + std::to_string(i) + "]";
    if (s.name().empty()) throw std::invalid_argument(f + ".name must not be empty");
    if (!names.insert(s.name()).second) throw std::invalid_argument(f + ".name '" + s.name() + "' is used twice");
    CheckName(s.target(), f + ".target");
    CheckName(s.source(), f + ".source");
    if (!(s.rate_hz() >= 0 && s.rate_hz() <= 1000)) throw std::invalid_argument(f + ".rate_hz must be in [0, 1000]");
  }
  return cfg;
}

config::ServerConfig LoadConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("config: cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return ParseConfig(ss.str());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace framegraph::server
