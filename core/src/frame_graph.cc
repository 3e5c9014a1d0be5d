// FrameGraph: tf2 BufferCore semantics (ROS 2) over lock-free readers.
//
// Design (see also time_cache.h, frame_table.h, epoch.h):
//  - Writers (Set, Clear, RemoveStaleFrames) serialise on write_mu_. Readers take no lock: they
//    find frames through the lock-free FrameTable and read each link through that frame's
//    seqlock, inside an EpochGuard that keeps every pointer they loaded alive. A reader writes
//    only its own epoch slot (its own cache line), so readers do not bounce shared lines.
//  - Transformable requests are under req_mu_, indexed by the names of the frames on the target's
//    and source's current chains; a Set re-tests only the requests indexed under its child frame.
//    Callbacks run after every lock is released.
#include "framegraph/core/frame_graph.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <mutex>
#include <new>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>

#include "epoch.h"
#include "frame_table.h"
#include "pose_math.h"
#include "time_cache.h"

namespace framegraph::core {

using internal::CacheKind;
using internal::EpochGuard;
using internal::Frame;
using internal::LatestMeta;
using internal::LinkRead;
using internal::Pose;
using internal::Sample;

namespace {

constexpr int kMaxGraphDepth = 1000;  // tf2's MAX_GRAPH_DEPTH

std::string Quoted(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  out += s;
  out += '"';
  return out;
}

RigidTransform ToRigid(const Pose& X) {
  return RigidTransform(Rotation::MakeUnchecked(Eigen::Quaterniond(X.q[0], X.q[1], X.q[2], X.q[3])),
                        Eigen::Vector3d(X.p[0], X.p[1], X.p[2]));
}

/// A tiny stack-first vector for the latest-common-time walk (no heap for chains <= 32).
class LctList {
 public:
  void push_back(const LatestMeta& m) {
    if (size_ < inline_.size()) {
      inline_[size_++] = m;
    } else {
      overflow_.push_back(m);
      ++size_;
    }
  }
  std::size_t size() const { return size_; }
  const LatestMeta& operator[](std::size_t i) const {
    return i < inline_.size() ? inline_[i] : overflow_[i - inline_.size()];
  }

 private:
  std::array<LatestMeta, 32> inline_{};
  std::vector<LatestMeta> overflow_;
  std::size_t size_ = 0;
};

/// Storage for up to N trivially destructible T, constructed one by one by the user.
template <typename T, std::size_t N>
struct RawArray {
  static_assert(std::is_trivially_destructible_v<T>);
  T* data() { return std::launder(reinterpret_cast<T*>(bytes)); }
  alignas(T) unsigned char bytes[sizeof(T) * N];
};

}  // namespace

Status ValidateFrameName(std::string_view name) {
  if (name.empty()) return InvalidArgument("frame name \"\" is invalid: frame names must not be empty");
  if (name.front() == '/') {
    return InvalidArgument("frame name " + Quoted(name) + " is invalid: frame names must not start with '/'");
  }
  for (const char c : name) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      return InvalidArgument("frame name " + Quoted(name) + " is invalid: frame names must not contain whitespace");
    }
  }
  return Ok{};
}

class FrameGraph::Impl {
 public:
  explicit Impl(const FrameGraphOptions& options) : cache_ns_(options.cache_time.count()) {}

  struct WalkFailure {
    Error error;
    std::int64_t link_newest_ns = 0;  ///< for a past extrapolation: the failing link's newest stamp
  };

  // ---------------------------------------------------------------- readers (hold an EpochGuard)

  std::string AllFramesAsString() const {
    std::string out;
    const FrameId end = table_.end_id();
    for (FrameId id = 1; id < end; ++id) {
      const Frame* f = table_.Get(id);
      if (f == nullptr || f->kind_w() == CacheKind::kNone) continue;
      const LatestMeta m = f->ReadLatest();
      const Frame* p = m.parent == kNoFrame ? nullptr : table_.Get(m.parent);
      out += "Frame " + f->name() + " exists with parent " + (p ? p->name() : std::string("NO_PARENT")) + ".\n";
    }
    return out;
  }

  Error LoopError() const {
    return Error{ErrorCode::kLookup,
                 "The tf tree is invalid because it contains a loop.\n" + AllFramesAsString() + "\n",
                 ExtrapolationKind::kNone};
  }

  static Error ConnectivityError(const Frame& target, const Frame& source) {
    return Error{ErrorCode::kConnectivity,
                 "Could not find a connection between '" + target.name() + "' and '" + source.name() +
                     "' because they are not part of the same tree.Tf has two or more unconnected trees.",
                 ExtrapolationKind::kNone};
  }

  static WalkFailure ExtrapolationError(const LinkRead& r, std::int64_t t_ns, const Frame& target,
                                        const Frame& source) {
    using S = LinkRead::Status;
    WalkFailure w;
    w.error.code = ErrorCode::kExtrapolation;
    const std::string t = FormatSeconds(FromNanoseconds(t_ns));
    switch (r.status) {
      case S::kEmpty:
        w.error.extrapolation = ExtrapolationKind::kNoData;
        w.error.message = "Lookup would require extrapolation at time " + t + ", but only time " +
                          FormatSeconds(kTimeZero) + " is in the buffer";
        break;
      case S::kSingleMismatch:
        w.error.extrapolation = ExtrapolationKind::kNoData;
        w.error.message = "Lookup would require extrapolation at time " + t + ", but only time " +
                          FormatSeconds(FromNanoseconds(r.oldest_ns)) + " is in the buffer";
        break;
      case S::kFuture:
        w.error.extrapolation = ExtrapolationKind::kFuture;
        w.error.message = "Lookup would require extrapolation into the future.  Requested time " + t +
                          " but the latest data is at time " + FormatSeconds(FromNanoseconds(r.newest_ns));
        break;
      case S::kPast:
        w.error.extrapolation = ExtrapolationKind::kPast;
        w.error.message = "Lookup would require extrapolation into the past.  Requested time " + t +
                          " but the earliest data is at time " + FormatSeconds(FromNanoseconds(r.oldest_ns));
        w.link_newest_ns = r.newest_ns;
        break;
      case S::kOk:
      case S::kNoCache:
        break;
    }
    w.error.message += ", when looking up transform from frame [" + source.name() + "] to frame [" +
                       target.name() + "]";
    return w;
  }

  /// tf2's getLatestCommonTime (ROS 2). target != source.
  bool LatestCommonTime(const Frame& target, const Frame& source, std::int64_t* t_ns, WalkFailure* fail) const {
    constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
    LctList lct;
    std::int64_t common = kMax;
    FrameId frame = source.id();
    int depth = 0;
    for (;;) {
      const Frame* f = table_.Get(frame);
      if (f == nullptr) break;
      const LatestMeta m = f->ReadLatest();
      if (m.parent == kNoFrame) break;
      if (m.stamp_ns != 0) common = std::min(common, m.stamp_ns);
      lct.push_back(m);
      frame = m.parent;
      if (frame == target.id()) {
        *t_ns = common == kMax ? 0 : common;
        return true;
      }
      if (++depth > kMaxGraphDepth) {
        fail->error = LoopError();
        return false;
      }
    }
    frame = target.id();
    depth = 0;
    common = kMax;
    FrameId common_parent = kNoFrame;
    for (;;) {
      const Frame* f = table_.Get(frame);
      if (f == nullptr) break;
      const LatestMeta m = f->ReadLatest();
      if (m.parent == kNoFrame) break;
      if (m.stamp_ns != 0) common = std::min(common, m.stamp_ns);
      bool found = false;
      for (std::size_t i = 0; i < lct.size(); ++i) {
        if (lct[i].parent == m.parent) {
          found = true;
          break;
        }
      }
      if (found) {
        common_parent = m.parent;
        break;
      }
      frame = m.parent;
      if (frame == source.id()) {
        *t_ns = common == kMax ? 0 : common;
        return true;
      }
      if (++depth > kMaxGraphDepth) {
        fail->error = LoopError();
        return false;
      }
    }
    if (common_parent == kNoFrame) {
      fail->error = ConnectivityError(target, source);
      return false;
    }
    for (std::size_t i = 0; i < lct.size(); ++i) {
      if (lct[i].stamp_ns != 0) common = std::min(common, lct[i].stamp_ns);
      if (lct[i].parent == common_parent) break;
    }
    *t_ns = common == kMax ? 0 : common;
    return true;
  }

  /// tf2's walkToTopParent (ROS 2). target != source. On success *X_TS (if compute) and *t_ns
  /// (the resolved time) are set.
  bool Walk(const Frame& target, const Frame& source, std::int64_t* t_ns, bool compute, Pose* X_TS,
            WalkFailure* fail) const {
    if (*t_ns != 0) return WalkAt(target, source, *t_ns, compute, X_TS, fail);
    // Latest: a reader does not stop the writer, so data at the resolved time may be pruned
    // before the walk reaches it if this thread stalls for a whole cache_time; then resolve again.
    for (int attempt = 0;; ++attempt) {
      std::int64_t t = 0;
      switch (LatestFast(target, source, &t, compute, X_TS, fail)) {
        case FastOutcome::kDone:
          *t_ns = t;
          return true;
        case FastOutcome::kFailed:
          return false;
        case FastOutcome::kTooDeep:
          if (!LatestCommonTime(target, source, &t, fail)) return false;
          break;
        case FastOutcome::kWalk:
          break;
      }
      if (WalkAt(target, source, t, compute, X_TS, fail)) {
        *t_ns = t;
        return true;
      }
      if (fail->error.extrapolation != ExtrapolationKind::kPast || attempt >= 3) return false;
    }
  }

  enum class FastOutcome { kDone, kFailed, kWalk, kTooDeep };
  static constexpr std::size_t kFastDepth = 32;

  /// Latest common time (exactly as LatestCommonTime) while reading each link's newest sample.
  /// If every link the result needs has its newest sample at the resolved time (or is static),
  /// the walk at that time would read exactly these samples, so they are composed directly
  /// (kDone). Otherwise *t_ns is the resolved time and the caller walks (kWalk). Chains deeper
  /// than kFastDepth give kTooDeep.
  FastOutcome LatestFast(const Frame& target, const Frame& source, std::int64_t* t_ns, bool compute, Pose* X_TS,
                         WalkFailure* fail) const {
    constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
    // Uninitialised storage: value-initialising 2 x 32 reads costs more than the whole walk.
    RawArray<internal::NewestRead, kFastDepth> src_storage;
    RawArray<internal::NewestRead, kFastDepth> tgt_storage;
    internal::NewestRead* const src = src_storage.data();
    internal::NewestRead* const tgt = tgt_storage.data();
    std::size_t ns = 0;
    std::size_t nt = 0;
    const auto usable = [](const internal::NewestRead* reads, std::size_t n, std::int64_t t) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!reads[i].is_static && reads[i].stamp_ns != t) return false;
      }
      return true;
    };
    const auto product = [](const internal::NewestRead* reads, std::size_t n) {
      Pose X;
      for (std::size_t i = 0; i < n; ++i) X = internal::Compose(reads[i].X_PC, X);
      return X;
    };
    std::int64_t common = kMax;
    FrameId frame = source.id();
    for (;;) {
      const Frame* f = table_.Get(frame);
      if (f == nullptr) break;
      if (ns == kFastDepth) return FastOutcome::kTooDeep;
      internal::NewestRead& r = *new (&src[ns]) internal::NewestRead;
      f->ReadNewest(&r);
      if (r.parent == kNoFrame) break;
      ++ns;
      if (!r.is_static) common = std::min(common, r.stamp_ns);
      frame = r.parent;
      if (frame == target.id()) {  // the target is on the source's chain
        *t_ns = common == kMax ? 0 : common;
        if (!usable(src, ns, *t_ns)) return FastOutcome::kWalk;
        if (compute) *X_TS = product(src, ns);
        return FastOutcome::kDone;
      }
    }
    common = kMax;
    frame = target.id();
    std::size_t common_index = kFastDepth;
    for (;;) {
      const Frame* f = table_.Get(frame);
      if (f == nullptr) break;
      if (nt == kFastDepth) return FastOutcome::kTooDeep;
      internal::NewestRead& r = *new (&tgt[nt]) internal::NewestRead;
      f->ReadNewest(&r);
      if (r.parent == kNoFrame) break;
      ++nt;
      if (!r.is_static) common = std::min(common, r.stamp_ns);
      for (std::size_t i = 0; i < ns; ++i) {
        if (src[i].parent == r.parent) {
          common_index = i;
          break;
        }
      }
      if (common_index != kFastDepth) break;
      frame = r.parent;
      if (frame == source.id()) {  // the source is on the target's chain
        *t_ns = common == kMax ? 0 : common;
        if (!usable(tgt, nt, *t_ns)) return FastOutcome::kWalk;
        if (compute) *X_TS = internal::Inverse(product(tgt, nt));
        return FastOutcome::kDone;
      }
    }
    if (common_index == kFastDepth) {
      fail->error = ConnectivityError(target, source);
      return FastOutcome::kFailed;
    }
    for (std::size_t i = 0; i <= common_index; ++i) {
      if (!src[i].is_static) common = std::min(common, src[i].stamp_ns);
    }
    *t_ns = common == kMax ? 0 : common;
    if (!usable(tgt, nt, *t_ns) || !usable(src, common_index + 1, *t_ns)) return FastOutcome::kWalk;
    if (compute) {
      *X_TS = internal::Compose(internal::Inverse(product(tgt, nt)), product(src, common_index + 1));
    }
    return FastOutcome::kDone;
  }

  /// tf2's walkToTopParent (ROS 2) at a resolved time.
  bool WalkAt(const Frame& target, const Frame& source, std::int64_t t, bool compute, Pose* X_TS,
              WalkFailure* fail) const {
    // Source side: X_top_source.
    Pose X_top_S;
    FrameId frame = source.id();
    FrameId top = frame;
    bool extrapolation_might_have_occurred = false;
    LinkRead failed_read;
    int depth = 0;
    for (;;) {
      if (frame == target.id()) {  // the target is on the source's chain
        if (compute) *X_TS = X_top_S;
        return true;
      }
      const Frame* f = table_.Get(frame);
      if (f == nullptr) {
        top = frame;
        break;
      }
      const LinkRead r = f->ReadAt(t);
      if (r.status == LinkRead::Status::kNoCache) {
        top = frame;
        break;
      }
      if (r.status != LinkRead::Status::kOk) {
        top = frame;
        extrapolation_might_have_occurred = true;
        failed_read = r;
        break;
      }
      if (compute) X_top_S = internal::Compose(r.X_PC, X_top_S);
      frame = r.parent;
      if (++depth > kMaxGraphDepth) {
        fail->error = LoopError();
        return false;
      }
    }
    // Target side: X_top_target, up to `top`.
    Pose X_top_T;
    frame = target.id();
    depth = 0;
    while (frame != top) {
      if (frame == source.id()) {  // the source is on the target's chain
        if (compute) *X_TS = internal::Inverse(X_top_T);
        return true;
      }
      const Frame* f = table_.Get(frame);
      if (f == nullptr) break;
      const LinkRead r = f->ReadAt(t);
      if (r.status == LinkRead::Status::kNoCache) break;
      if (r.status != LinkRead::Status::kOk) {
        *fail = ExtrapolationError(r, t, target, source);
        return false;
      }
      if (compute) X_top_T = internal::Compose(r.X_PC, X_top_T);
      frame = r.parent;
      if (++depth > kMaxGraphDepth) {
        fail->error = LoopError();
        return false;
      }
    }
    if (frame != top) {
      if (extrapolation_might_have_occurred) {
        *fail = ExtrapolationError(failed_read, t, target, source);
      } else {
        fail->error = ConnectivityError(target, source);
      }
      return false;
    }
    if (compute) *X_TS = internal::Compose(internal::Inverse(X_top_T), X_top_S);
    return true;
  }

  /// lookupTransform's validateFrameId.
  const Frame* ValidateForLookup(std::string_view name, const char* arg, Error* err) const {
    if (name.empty()) {
      *err = InvalidArgument(std::string("Invalid argument \"\" passed to lookupTransform argument ") + arg +
                             " - in tf2 frame_ids cannot be empty");
      return nullptr;
    }
    if (name.front() == '/') {
      *err = InvalidArgument("Invalid argument " + Quoted(name) + " passed to lookupTransform argument " + arg +
                             " - in tf2 frame_ids cannot start with a '/'");
      return nullptr;
    }
    const Frame* f = table_.Find(name);
    if (f == nullptr) {
      *err = Error{ErrorCode::kLookup,
                   Quoted(name) + " passed to lookupTransform argument " + arg + " does not exist. ",
                   ExtrapolationKind::kNone};
    }
    return f;
  }

  /// canTransform's id check (ROS 2 texts).
  const Frame* ValidateForCan(std::string_view name, const char* arg, Error* err) const {
    const char* reason = nullptr;
    const Frame* f = nullptr;
    ErrorCode code = ErrorCode::kInvalidArgument;
    if (name.empty()) {
      reason = "in tf2 frame_ids cannot be empty";
    } else if (name.front() == '/') {
      reason = "in tf2 frame_ids cannot start with a '/'";
    } else {
      f = table_.Find(name);
      if (f == nullptr) {
        reason = "frame does not exist";
        code = ErrorCode::kLookup;
      }
    }
    if (f == nullptr) {
      *err = Error{code, "Invalid frame ID " + Quoted(name) + " passed to canTransform argument " + arg + " - " + reason,
                   ExtrapolationKind::kNone};
    }
    return f;
  }

  Result<StampedTransform> Lookup(std::string_view target, std::string_view source, TimePoint time) const {
    if (target == source) {
      StampedTransform out;
      out.stamp = time;
      if (time == kTimeZero) {
        if (const Frame* f = table_.Find(target)) out.stamp = FromNanoseconds(f->ReadLatest().stamp_ns);
      }
      return out;
    }
    Error err;
    const Frame* tf = ValidateForLookup(target, "target_frame", &err);
    if (tf == nullptr) return err;
    const Frame* sf = ValidateForLookup(source, "source_frame", &err);
    if (sf == nullptr) return err;
    std::int64_t t = ToNanoseconds(time);
    Pose X_TS;
    WalkFailure fail;
    if (!Walk(*tf, *sf, &t, true, &X_TS, &fail)) return std::move(fail.error);
    return StampedTransform{FromNanoseconds(t), ToRigid(X_TS)};
  }

  Status CanTransformFrames(const Frame& target, const Frame& source, TimePoint time, WalkFailure* fail) const {
    if (target.id() == source.id()) return Ok{};
    std::int64_t t = ToNanoseconds(time);
    if (!Walk(target, source, &t, false, nullptr, fail)) return fail->error;
    return Ok{};
  }

  // ---------------------------------------------------------------- writers (hold write_mu_)

  FrameId LatestParent(const Frame& f) const { return f.ReadLatest().parent; }

  mutable std::mutex write_mu_;
  internal::FrameTable table_;
  internal::Reclaimer reclaimer_;
  const std::int64_t cache_ns_;

  // ---------------------------------------------------------------- transformable requests
  enum class Outcome { kPending, kAvailable, kImpossible };
  struct Request {
    std::string target;
    std::string source;
    TimePoint time;
    TransformableCallback callback;
    std::vector<std::string> deps;
  };

  /// Decides a request now. Never holds a graph lock.
  Outcome Evaluate(const Request& r) const {
    if (r.target == r.source) return Outcome::kAvailable;
    // A name Set would reject can never appear.
    if (!ValidateFrameName(r.target).ok() || !ValidateFrameName(r.source).ok()) return Outcome::kImpossible;
    EpochGuard guard;
    const Frame* tf = table_.Find(r.target);
    const Frame* sf = table_.Find(r.source);
    if (tf == nullptr || sf == nullptr) return Outcome::kPending;
    WalkFailure fail;
    if (CanTransformFrames(*tf, *sf, r.time, &fail).ok()) return Outcome::kAvailable;
    const std::int64_t t = ToNanoseconds(r.time);
    if (t != 0) {
      // tf2: time + cache_time < latest common time can never be filled.
      std::int64_t lct = 0;
      WalkFailure lct_fail;
      if (LatestCommonTime(*tf, *sf, &lct, &lct_fail) && lct != 0 && t + cache_ns_ < lct) return Outcome::kImpossible;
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
    : options_(options), impl_(std::make_unique<Impl>(options_)) {}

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
  if (Status s = ValidateFrameName(parent); !s.ok()) return InvalidArgument("parent " + s.error().message);
  if (Status s = ValidateFrameName(child); !s.ok()) return InvalidArgument("child " + s.error().message);
  if (parent == child) {
    return InvalidArgument("cannot set frame " + Quoted(child) + " as its own parent (TF_SELF_TRANSFORM)");
  }
  const Eigen::Vector3d& p = X_PC.translation();
  const Eigen::Quaterniond& q = X_PC.rotation().quaternion();
  if (!p.allFinite() || !q.coeffs().allFinite()) {
    return InvalidArgument("transform for child frame " + Quoted(child) + " has a non-finite value (TF_NAN_INPUT)");
  }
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
      return old_data_error();
    }
    cf->authority = std::string(authority);
    impl_->reclaimer_.Retire(retired);
    impl_->reclaimer_.Collect();
  }
  if (impl_->pending_.load(std::memory_order_relaxed) != 0) impl_->Retest(child);
  return Ok{};
}

Result<StampedTransform> FrameGraph::Lookup(std::string_view target, std::string_view source, TimePoint time) const {
  EpochGuard guard;
  return impl_->Lookup(target, source, time);
}

Result<StampedTransform> FrameGraph::Lookup(std::string_view target, TimePoint target_time, std::string_view source,
                                            TimePoint source_time, std::string_view fixed) const {
  EpochGuard guard;
  Error err;
  if (impl_->ValidateForLookup(target, "target_frame", &err) == nullptr) return err;
  if (impl_->ValidateForLookup(source, "source_frame", &err) == nullptr) return err;
  if (impl_->ValidateForLookup(fixed, "fixed_frame", &err) == nullptr) return err;
  Result<StampedTransform> X_FS = impl_->Lookup(fixed, source, source_time);
  if (!X_FS.ok()) return std::move(X_FS).error();
  Result<StampedTransform> X_TF = impl_->Lookup(target, fixed, target_time);
  if (!X_TF.ok()) return std::move(X_TF).error();
  return StampedTransform{X_TF->stamp, X_TF->X_target_source * X_FS->X_target_source};
}

Status FrameGraph::CanTransform(std::string_view target, std::string_view source, TimePoint time) const {
  if (target == source) return Ok{};
  EpochGuard guard;
  Error err;
  const Frame* tf = impl_->ValidateForCan(target, "target_frame", &err);
  if (tf == nullptr) return err;
  const Frame* sf = impl_->ValidateForCan(source, "source_frame", &err);
  if (sf == nullptr) return err;
  Impl::WalkFailure fail;
  return impl_->CanTransformFrames(*tf, *sf, time, &fail);
}

Status FrameGraph::CanTransform(std::string_view target, TimePoint target_time, std::string_view source,
                                TimePoint source_time, std::string_view fixed) const {
  EpochGuard guard;
  Error err;
  const Frame* tf = impl_->ValidateForCan(target, "target_frame", &err);
  if (tf == nullptr) return err;
  const Frame* sf = impl_->ValidateForCan(source, "source_frame", &err);
  if (sf == nullptr) return err;
  const Frame* ff = impl_->ValidateForCan(fixed, "fixed_frame", &err);
  if (ff == nullptr) return err;
  Impl::WalkFailure fail;
  if (Status s = impl_->CanTransformFrames(*tf, *ff, target_time, &fail); !s.ok()) return s;
  return impl_->CanTransformFrames(*ff, *sf, source_time, &fail);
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

std::size_t FrameGraph::RemoveStaleFrames(TimePoint now, Duration horizon) {
  std::lock_guard<std::mutex> lock(impl_->write_mu_);
  EpochGuard guard;
  auto& table = impl_->table_;
  const std::int64_t cutoff = ToNanoseconds(now) - horizon.count();
  std::vector<FrameId> stale;
  const FrameId end = table.end_id();
  for (FrameId id = 1; id < end; ++id) {
    const Frame* f = table.Get(id);
    if (f == nullptr || f->kind_w() != CacheKind::kDynamic) continue;
    Sample newest;
    if (!f->ReadLatestSample_w(&newest) || newest.stamp_ns < cutoff) stale.push_back(id);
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
}

std::uint64_t FrameGraph::AddTransformableRequest(std::string_view target, std::string_view source, TimePoint time,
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
