// FrameGraph: tf2 BufferCore semantics (ROS 2) over lock-free readers.
//
// Design (see also FRAME_GRAPH_NOTES.md, time_cache.h, frame_table.h, epoch.h):
//  - Writers (Set, Clear, RemoveStaleFrames) serialise on write_mu_. Readers take no lock: they
//    find frames through the lock-free FrameTable and read each link through that frame's
//    seqlock, inside an EpochGuard that keeps every pointer they loaded alive. A reader writes
//    only its own epoch slot (its own cache line), so readers do not bounce shared lines.
//  - Every question about a path between two frames (a lookup at a time, a can-transform, the
//    latest common time, the latest lookup) is answered by one tree walk, Impl::Walk, templated
//    on an accumulator that decides how a link is read and what is kept (tf2's walkToTopParent
//    with its TransformAccum / CanTransformAccum, and getLatestCommonTime folded into the same
//    walk).
//  - Transformable requests are under req_mu_, indexed by the names of the frames on the target's
//    and source's current chains; a Set re-tests only the requests indexed under its child frame.
//    Callbacks run after every lock is released.
#include "framegraph/core/frame_graph.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <mutex>
#include <new>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>

#include "epoch.h"
#include "frame_table.h"
#include "graph_walk.h"
#include "framegraph/core/assert.h"
#include "framegraph/core/format.h"
#include "framegraph/core/segment.h"
#include "framegraph/core/str_cat.h"
#include "pose_math.h"
#include "time_cache.h"

namespace framegraph::core {

using internal::CacheKind;
using internal::EpochGuard;
using internal::Frame;
using internal::LinkRead;
using internal::NewestRead;
using internal::Pose;
using internal::kMaxGraphDepth;
using internal::QuotedName;
using internal::Sample;

class FrameGraph::Impl : public internal::GraphWalker<internal::FrameTable> {
 public:
  // The walker keeps a reference to table_, constructed after it; it reads nothing before then.
  explicit Impl(const FrameGraphOptions& options)
      : GraphWalker(table_),
        cache_ns_(options.cache_time.count()),
        max_name_bytes_(options.max_frame_name_bytes),
        max_frames_(options.max_frames),
        arrival_clock_(options.arrival_clock),
        segment_(options.segment) {}


  SteadyTime Now() const { return arrival_clock_ ? arrival_clock_() : std::chrono::steady_clock::now(); }

  // ---------------------------------------------------------------- writers (hold write_mu_)

  FrameId LatestParent(const Frame& f) const { return f.ReadLatest().parent; }

  mutable std::mutex write_mu_;
  internal::FrameTable table_;
  internal::Reclaimer reclaimer_;
  const std::int64_t cache_ns_;
  const std::size_t max_name_bytes_;
  const std::size_t max_frames_;
  const std::function<SteadyTime()> arrival_clock_;
  SegmentWriter* const segment_;  ///< the mirror, written under write_mu_; may be null

  // ---------------------------------------------------------------- transformable requests
  enum class Outcome { kPending, kAvailable, kImpossible };
  struct Request {
    std::string target;
    std::string source;
    QueryTime time;
    TransformableCallback callback;
    std::vector<std::string> deps;
  };

  /// Decides a request now. Never holds a graph lock.
  Outcome Evaluate(const Request& r) const {
    if (r.target == r.source) return Outcome::kAvailable;
    // A name Set would reject can never appear.
    if (!ValidateFrameName(r.target, max_name_bytes_).ok() || !ValidateFrameName(r.source, max_name_bytes_).ok()) {
      return Outcome::kImpossible;
    }
    EpochGuard guard;
    const Frame* tf = table_.Find(r.target);
    const Frame* sf = table_.Find(r.source);
    if (tf == nullptr || sf == nullptr) return Outcome::kPending;
    WalkFailure fail;
    if (CanTransformFrames(*tf, *sf, r.time, &fail).ok()) return Outcome::kAvailable;
    if (!r.time.is_latest()) {
      const std::int64_t t = ToNanoseconds(r.time.time());
      // tf2: time + cache_time < latest common time can never be filled.
      std::optional<std::int64_t> lct;
      WalkFailure lct_fail;
      if (LatestCommonTime(*tf, *sf, &lct, &lct_fail) && lct && t + cache_ns_ < *lct) return Outcome::kImpossible;
      // ros/geometry2#524: a past extrapolation whose time is older than (newest - cache_time) of
      // the failing link: any sample that could fill it would be rejected as old data.
      if (fail.error.extrapolation == ExtrapolationKind::kPast && t < fail.link_newest_ns - cache_ns_) {
        return Outcome::kImpossible;
      }
    }
    return Outcome::kPending;
  }

  /// The frame `name` and its ancestors along the newest parents.
  void CollectChain(std::string_view name, std::vector<std::string>* out) const {
    out->emplace_back(name);
    EpochGuard guard;
    const Frame* f = table_.Find(name);
    for (int depth = 0; f != nullptr && depth <= kMaxGraphDepth; ++depth) {
      const FrameId parent = f->ReadLatest().parent;
      if (parent == kNoFrame) break;
      f = table_.Get(parent);
      if (f != nullptr) out->push_back(f->name());
    }
  }

  void IndexLocked(std::uint64_t id, Request& r) {
    r.deps.clear();
    CollectChain(r.target, &r.deps);
    CollectChain(r.source, &r.deps);
    for (const std::string& d : r.deps) by_frame_[d].insert(id);
  }
  void UnindexLocked(std::uint64_t id, const Request& r) {
    for (const std::string& d : r.deps) {
      auto it = by_frame_.find(d);
      if (it == by_frame_.end()) continue;
      it->second.erase(id);
      if (it->second.empty()) by_frame_.erase(it);
    }
  }

  /// Re-tests the requests that depend on `child`; runs finished callbacks after unlocking.
  void Retest(std::string_view child) {
    std::vector<std::pair<TransformableCallback, Transformability>> done;
    {
      std::lock_guard<std::mutex> lock(req_mu_);
      auto it = by_frame_.find(std::string(child));
      if (it == by_frame_.end()) return;
      const std::vector<std::uint64_t> ids(it->second.begin(), it->second.end());
      for (const std::uint64_t id : ids) {
        auto rit = requests_.find(id);
        if (rit == requests_.end()) continue;
        Request& r = rit->second;
        const Outcome o = Evaluate(r);
        UnindexLocked(id, r);
        if (o == Outcome::kPending) {
          IndexLocked(id, r);
          continue;
        }
        done.emplace_back(std::move(r.callback),
                          o == Outcome::kAvailable ? Transformability::kAvailable : Transformability::kImpossible);
        requests_.erase(rit);
        pending_.fetch_sub(1, std::memory_order_relaxed);
      }
    }
    for (auto& [callback, outcome] : done) callback(outcome);
  }

  std::mutex req_mu_;
  std::atomic<std::size_t> pending_{0};
  std::uint64_t next_request_ = 1;
  std::unordered_map<std::uint64_t, Request> requests_;
  std::unordered_map<std::string, std::unordered_set<std::uint64_t>> by_frame_;
};

FrameGraph::FrameGraph(FrameGraphOptions options)
    : options_(std::move(options)), impl_(std::make_unique<Impl>(options_)) {}

FrameGraph::~FrameGraph() {
  // Pending requests are cancelled, so nobody waits forever on a destroyed graph.
  std::vector<TransformableCallback> callbacks;
  {
    std::lock_guard<std::mutex> lock(impl_->req_mu_);
    for (auto& [id, r] : impl_->requests_) callbacks.push_back(std::move(r.callback));
    impl_->requests_.clear();
    impl_->by_frame_.clear();
  }
  for (auto& cb : callbacks) cb(Transformability::kCancelled);
}

Status FrameGraph::Set(std::string_view parent, std::string_view child, TimePoint stamp, const RigidTransform& X_PC,
                       bool is_static, std::string_view authority) {
  if (Status s = ValidateFrameName(parent, impl_->max_name_bytes_); !s.ok()) {
    return InvalidArgument("parent " + s.error().message);
  }
  if (Status s = ValidateFrameName(child, impl_->max_name_bytes_); !s.ok()) {
    return InvalidArgument("child " + s.error().message);
  }
  if (Status s = ValidateAuthority(authority); !s.ok()) return s;
  if (parent == child) {
    return InvalidArgument("cannot set frame " + QuotedName(child) + " as its own parent (TF_SELF_TRANSFORM)");
  }
  const Eigen::Vector3d& p = X_PC.translation();
  const Eigen::Quaterniond& q = X_PC.rotation().quaternion();
  if (!p.allFinite() || !q.coeffs().allFinite()) {
    return InvalidArgument("transform for child frame " + QuotedName(child) +
                           " has a non-finite value (TF_NAN_INPUT)");
  }
  const SteadyTime arrival = impl_->Now();  // outside the writer lock: a clock may be slow
  {
    std::lock_guard<std::mutex> lock(impl_->write_mu_);
    EpochGuard guard;  // we read through the reader paths too
    auto& table = impl_->table_;
    const Frame* pf = table.Find(parent);
    Frame* cf = const_cast<Frame*>(table.Find(child));
    if (pf != nullptr && cf != nullptr) {
      // Reject an edge that would close a loop through the newest parents.
      std::vector<const Frame*> chain{pf};
      for (const Frame* f = pf; chain.size() <= static_cast<std::size_t>(kMaxGraphDepth);) {
        const FrameId up = impl_->LatestParent(*f);
        if (up == kNoFrame) break;
        if (up == cf->id()) {
          std::string loop = cf->name();
          for (auto it = chain.rbegin(); it != chain.rend(); ++it) loop += " -> " + (*it)->name();
          loop += " -> " + cf->name();
          return InvalidArgument("adding edge " + std::string(parent) + " -> " + std::string(child) +
                                 " would close the loop " + loop);
        }
        f = table.Get(up);
        if (f == nullptr) break;
        chain.push_back(f);
      }
    }
    const std::int64_t t = ToNanoseconds(stamp);
    const auto old_data_error = [&] {
      return InvalidArgument("TF_OLD_DATA ignoring data from the past for frame " + std::string(child) + " at time " +
                             FormatSeconds(stamp) + " according to authority " + std::string(authority) +
                             "\nPossible reasons are listed at http://wiki.ros.org/tf/Errors%20explained");
    };
    if (!is_static && cf != nullptr && cf->kind_w() == CacheKind::kDynamic) {
      Sample newest;
      if (cf->ReadLatestSample_w(&newest) && t < newest.stamp_ns - impl_->cache_ns_) return old_data_error();
    }
    const std::size_t new_frames = (cf == nullptr ? 1u : 0u) + (pf == nullptr ? 1u : 0u);
    if (new_frames > 0 && table.live_w() + new_frames > impl_->max_frames_) {
      return InvalidArgument("the graph already holds " + std::to_string(table.live_w()) +
                             " frames, its limit (max_frames " + std::to_string(impl_->max_frames_) +
                             "): frame " + QuotedName(cf == nullptr ? child : parent) + " not added");
    }
    // Child first, then parent: the id order tf2's setTransform produces.
    if (cf == nullptr) cf = table.Create(child, impl_->reclaimer_);
    if (pf == nullptr) pf = table.Create(parent, impl_->reclaimer_);
    if (pf == nullptr || cf == nullptr) return InvalidArgument("frame id space exhausted");
    Sample s;
    s.stamp_ns = t;
    s.parent = pf->id();
    for (int i = 0; i < 3; ++i) s.v[i] = p[i];
    s.v[3] = q.w();
    s.v[4] = q.x();
    s.v[5] = q.y();
    s.v[6] = q.z();
    internal::SampleBuffer* retired = nullptr;
    if (is_static) {
      cf->SetStatic_w(s, &retired);
    } else if (!cf->InsertDynamic_w(s, impl_->cache_ns_, &retired)) {
      if (impl_->segment_ != nullptr) impl_->segment_->OnPrune(child);  // the insert pruned first
      return old_data_error();
    }
    if (impl_->segment_ != nullptr) impl_->segment_->OnSet(parent, child, t, s.v, s.v + 3, is_static, authority);
    cf->authority = std::string(authority);
    cf->last_arrival = arrival;
    impl_->reclaimer_.Retire(retired);
    impl_->reclaimer_.Collect();
  }
  if (impl_->pending_.load(std::memory_order_relaxed) != 0) impl_->Retest(child);
  return Ok{};
}

Result<StampedTransform> FrameGraph::Lookup(std::string_view target, std::string_view source, TimePoint time) const {
  EpochGuard guard;
  return impl_->Lookup(target, source, QueryTime::At(time));
}

Result<StampedTransform> FrameGraph::LookupLatest(std::string_view target, std::string_view source) const {
  EpochGuard guard;
  return impl_->Lookup(target, source, QueryTime::Latest());
}

Result<StampedTransform> FrameGraph::Lookup(std::string_view target, std::string_view source, QueryTime time) const {
  EpochGuard guard;
  return impl_->Lookup(target, source, time);
}

Result<StampedTransform> FrameGraph::Lookup(std::string_view target, QueryTime target_time, std::string_view source,
                                            QueryTime source_time, std::string_view fixed) const {
  EpochGuard guard;
  return impl_->LookupTimeTravel(target, target_time, source, source_time, fixed);
}

Status FrameGraph::CanTransform(std::string_view target, std::string_view source, TimePoint time) const {
  EpochGuard guard;
  return impl_->CanTransform(target, source, QueryTime::At(time));
}

Status FrameGraph::CanTransformLatest(std::string_view target, std::string_view source) const {
  EpochGuard guard;
  return impl_->CanTransform(target, source, QueryTime::Latest());
}

Status FrameGraph::CanTransform(std::string_view target, std::string_view source, QueryTime time) const {
  EpochGuard guard;
  return impl_->CanTransform(target, source, time);
}

Status FrameGraph::CanTransform(std::string_view target, QueryTime target_time, std::string_view source,
                                QueryTime source_time, std::string_view fixed) const {
  EpochGuard guard;
  return impl_->CanTransform(target, target_time, source, source_time, fixed);
}

std::vector<FrameInfo> FrameGraph::Frames() const {
  std::vector<FrameInfo> out;
  {
    std::lock_guard<std::mutex> lock(impl_->write_mu_);
    EpochGuard guard;
    const auto& table = impl_->table_;
    const FrameId end = table.end_id();
    for (FrameId id = 1; id < end; ++id) {
      const Frame* f = table.Get(id);
      if (f == nullptr || f->kind_w() == CacheKind::kNone || f->count_w() == 0) continue;
      Sample newest;
      Sample oldest;
      f->ReadLatestSample_w(&newest);
      f->ReadOldestSample_w(&oldest);
      FrameInfo info;
      info.name = f->name();
      const Frame* p = table.Get(newest.parent);
      info.parent = p ? p->name() : std::string();
      info.is_static = f->kind_w() == CacheKind::kStatic;
      info.latest_stamp = FromNanoseconds(newest.stamp_ns);
      info.oldest_stamp = FromNanoseconds(oldest.stamp_ns);
      info.sample_count = f->count_w();
      info.authority = f->authority;
      out.push_back(std::move(info));
    }
  }
  std::sort(out.begin(), out.end(), [](const FrameInfo& a, const FrameInfo& b) { return a.name < b.name; });
  return out;
}

std::optional<FrameId> FrameGraph::FindFrame(std::string_view name) const {
  EpochGuard guard;
  const Frame* f = impl_->table_.Find(name);
  if (f == nullptr) return std::nullopt;
  return f->id();
}

std::size_t FrameGraph::RemoveStaleFrames(SteadyTime now, Duration horizon) {
  std::lock_guard<std::mutex> lock(impl_->write_mu_);
  EpochGuard guard;
  auto& table = impl_->table_;
  const SteadyTime cutoff = now - horizon;
  std::vector<FrameId> stale;
  const FrameId end = table.end_id();
  for (FrameId id = 1; id < end; ++id) {
    const Frame* f = table.Get(id);
    if (f == nullptr || f->kind_w() != CacheKind::kDynamic) continue;
    if (f->count_w() == 0 || f->last_arrival < cutoff) stale.push_back(id);
  }
  if (impl_->segment_ != nullptr) {
    for (const FrameId id : stale) impl_->segment_->OnRemove(table.Get(id)->name());
  }
  table.Remove(stale, impl_->reclaimer_);
  impl_->reclaimer_.Collect();
  return stale.size();
}

void FrameGraph::Clear() {
  std::lock_guard<std::mutex> lock(impl_->write_mu_);
  auto& table = impl_->table_;
  const FrameId end = table.end_id();
  for (FrameId id = 1; id < end; ++id) {
    if (Frame* f = table.GetMutable(id)) f->Clear_w();
  }
  if (impl_->segment_ != nullptr) impl_->segment_->OnClear();
}

std::uint64_t FrameGraph::AddTransformableRequest(std::string_view target, std::string_view source, QueryTime time,
                                                  TransformableCallback callback) {
  Impl::Request r{std::string(target), std::string(source), time, std::move(callback), {}};
  std::unique_lock<std::mutex> lock(impl_->req_mu_);
  const Impl::Outcome o = impl_->Evaluate(r);
  if (o != Impl::Outcome::kPending) {
    lock.unlock();
    if (o == Impl::Outcome::kAvailable) {
      r.callback(Transformability::kAvailable);
      return 0;
    }
    r.callback(Transformability::kImpossible);
    return std::numeric_limits<std::uint64_t>::max();
  }
  const std::uint64_t id = impl_->next_request_++;
  impl_->IndexLocked(id, r);
  impl_->requests_.emplace(id, std::move(r));
  impl_->pending_.fetch_add(1, std::memory_order_relaxed);
  return id;
}

bool FrameGraph::CancelTransformableRequest(std::uint64_t handle) {
  TransformableCallback callback;
  {
    std::lock_guard<std::mutex> lock(impl_->req_mu_);
    auto it = impl_->requests_.find(handle);
    if (it == impl_->requests_.end()) return false;
    impl_->UnindexLocked(handle, it->second);
    callback = std::move(it->second.callback);
    impl_->requests_.erase(it);
    impl_->pending_.fetch_sub(1, std::memory_order_relaxed);
  }
  if (callback) callback(Transformability::kCancelled);
  return true;
}

}  // namespace framegraph::core
