#include "framegraph/server/pose_streams.h"

#include <cmath>
#include <vector>

#include "framegraph/core/requests.h"

namespace framegraph::server {

constexpr std::size_t kMaxStreamNameBytes = 256;

struct PoseStreams::Stream {
  std::string name;
  std::string target;
  std::string source;
  double rate_hz = 0;
  std::mutex mutex;  // guards the fields below
  bool has_last = false;
  core::TimePoint last_stamp{};
  bool last_failed = false;
  bool deleted = false;
};

std::uint64_t PoseStreams::SeqOf(core::TimePoint stamp) {
  // Stamps the wire carries start at -2^31 s; the graph holds no earlier one (ValidateWireTime).
  constexpr std::int64_t kEarliestNs = core::kWireSecondsMin * 1'000'000'000;
  return static_cast<std::uint64_t>(core::ToNanoseconds(stamp)) - static_cast<std::uint64_t>(kEarliestNs);
}

core::Status ValidateStreamName(const std::string& name) {
  if (name.empty()) return core::InvalidArgument("pose stream name must not be empty");
  if (name.size() > kMaxStreamNameBytes) {
    return core::InvalidArgument("pose stream name is " + std::to_string(name.size()) + " bytes, more than " +
                                 std::to_string(kMaxStreamNameBytes));
  }
  for (const char ch : name) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) return core::InvalidArgument("pose stream name holds a control character");
  }
  return core::Ok{};
}

PoseStreams::PoseStreams(const core::FrameGraph& graph, PoseSink& sink, Timers& timers, std::size_t max_streams,
                         bool publishing)
    : graph_(graph), sink_(sink), timers_(timers), max_streams_(max_streams), publishing_(publishing) {}

PoseStreams::~PoseStreams() {
  // Pending ticks hold weak references only; marking every stream deleted stops the rest.
  std::lock_guard lock(mutex_);
  for (auto& [name, s] : streams_) {
    std::lock_guard slock(s->mutex);
    s->deleted = true;
  }
}

core::Status PoseStreams::Create(const core::CreateStreamOp& op) {
  if (core::Status s = ValidateStreamName(op.name); !s) return s;
  if (core::Status s = core::ValidateFrameName(op.target); !s) return s;
  if (core::Status s = core::ValidateFrameName(op.source); !s) return s;
  if (!(std::isfinite(op.rate_hz) && op.rate_hz >= 0 && op.rate_hz <= 1000)) {
    return core::InvalidArgument("pose stream rate_hz must be in [0, 1000]");
  }
  auto s = std::make_shared<Stream>();
  s->name = op.name;
  s->target = op.target;
  s->source = op.source;
  s->rate_hz = op.rate_hz;
  {
    std::lock_guard lock(mutex_);
    if (streams_.count(op.name) != 0) return core::InvalidArgument("pose stream '" + op.name + "' already exists");
    if (streams_.size() >= max_streams_) {
      return core::InvalidArgument("server has " + std::to_string(streams_.size()) +
                                   " pose streams, its limit (maxPoseStreams)");
    }
    streams_[op.name] = s;
  }
  if (op.rate_hz > 0) {
    ScheduleTick(s, Timers::Clock::now());
  } else {
    on_change_streams_.fetch_add(1);
    std::lock_guard lock(s->mutex);
    EvaluateLocked(*s, true);
  }
  return core::Ok{};
}

core::Status PoseStreams::Delete(const core::DeleteStreamOp& op) {
  std::shared_ptr<Stream> s;
  {
    std::lock_guard lock(mutex_);
    auto it = streams_.find(op.name);
    if (it == streams_.end()) return core::InvalidArgument("no pose stream named '" + op.name + "'");
    s = it->second;
    streams_.erase(it);
  }
  std::lock_guard lock(s->mutex);
  s->deleted = true;
  if (s->rate_hz == 0) on_change_streams_.fetch_sub(1);
  sink_.End(s->name);
  return core::Ok{};
}

void PoseStreams::StartPublishing() {
  if (publishing_.exchange(true, std::memory_order_acq_rel)) return;
  GraphChanged();  // the on-change streams' held-back evaluation (rate streams tick by themselves)
}

void PoseStreams::GraphChanged() {
  if (on_change_streams_.load(std::memory_order_relaxed) == 0) return;
  std::vector<std::shared_ptr<Stream>> streams;
  {
    std::lock_guard lock(mutex_);
    for (auto& [name, s] : streams_) {
      if (s->rate_hz == 0) streams.push_back(s);
    }
  }
  for (auto& s : streams) {
    std::lock_guard lock(s->mutex);
    if (!s->deleted) EvaluateLocked(*s, true);
  }
}

std::size_t PoseStreams::size() const {
  std::lock_guard lock(mutex_);
  return streams_.size();
}

void PoseStreams::ScheduleTick(const std::shared_ptr<Stream>& stream, Timers::Clock::time_point at) {
  std::weak_ptr<Stream> weak = stream;
  timers_.At(at, [this, weak, at] {
    std::shared_ptr<Stream> s = weak.lock();
    if (!s) return;
    {
      std::lock_guard lock(s->mutex);
      if (s->deleted) return;
      EvaluateLocked(*s, false);
    }
    const auto period =
        std::chrono::duration_cast<Timers::Clock::duration>(std::chrono::duration<double>(1.0 / s->rate_hz));
    Timers::Clock::time_point next = at + period;
    if (next < Timers::Clock::now()) next = Timers::Clock::now() + period;  // fell behind: skip, do not burst
    ScheduleTick(s, next);
  });
}

void PoseStreams::EvaluateLocked(Stream& s, bool on_change) {
  if (!publishing_.load(std::memory_order_acquire)) return;  // nothing counted, nothing remembered
  core::Result<core::StampedTransform> X = graph_.LookupLatest(s.target, s.source);
  if (!X) {
    // On-change evaluations run after every ingested sample: count an outage once.
    if (!on_change || !s.last_failed) failures_.fetch_add(1, std::memory_order_relaxed);
    s.last_failed = true;
    return;
  }
  s.last_failed = false;
  // Never republish a pose as new: same stamp, nothing to say.
  if (s.has_last && X->stamp == s.last_stamp) return;
  s.has_last = true;
  s.last_stamp = X->stamp;
  core::PoseStreamSample sample;
  sample.stream = s.name;
  sample.target = s.target;
  sample.source = s.source;
  sample.stamp = X->stamp;
  sample.X_target_source = X->X_target_source;
  sample.seq = SeqOf(X->stamp);
  sink_.Publish(sample);
  published_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace framegraph::server
