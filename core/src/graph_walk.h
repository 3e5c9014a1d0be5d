#pragma once

// The frame graph's one tree walk and its lookup entry points, over any frame storage: the
// process's own FrameGraph (frame_table.h, time_cache.h) and a read-only shared-memory segment
// written by framegraphd (segment.cc). One implementation of tf2's semantics, texts and check
// order for both, so a reply from shared memory is the reply the service would give.
//
// Table, the storage, provides (all reads, no locks):
//   FramePtr Get(FrameId) const;            // nullptr if no such frame (removed, out of range)
//   FramePtr Find(std::string_view) const;  // nullptr if unknown
//   FrameId end_id() const;                 // one past the largest id
// where FramePtr compares with nullptr and dereferences to a frame type F with:
//   FrameId id() const; a name() convertible to std::string_view; bool has_cache() const;
//   template <bool kWithPose> LinkRead ReadAt(std::int64_t) const;
//   LatestMeta ReadLatest() const; void ReadNewest(NewestRead*) const;
// (time_cache.h documents the read functions; the walk relies on each being one consistent read.)
//
// Callers of the FrameGraph's storage hold an EpochGuard around every call.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "framegraph/core/assert.h"
#include "framegraph/core/format.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/str_cat.h"
#include "hot_path.h"
#include "pose_math.h"
#include "ring_read.h"
#include "time_cache.h"

namespace framegraph::core::internal {

inline constexpr int kMaxGraphDepth = 1000;  // tf2's MAX_GRAPH_DEPTH

/// A name from a caller, quoted for a message: escaped, so the message stays printable whatever
/// the name holds, and cut if long (it may never have passed ValidateFrameName).
inline std::string QuotedName(std::string_view name) { return StrCat("\"", EscapeForMessage(name), "\""); }

inline RigidTransform ToRigid(const Pose& X) {
  return RigidTransform(Rotation::MakeUnchecked(Eigen::Quaterniond(X.q[0], X.q[1], X.q[2], X.q[3])),
                        Eigen::Vector3d(X.p[0], X.p[1], X.p[2]));
}

/// Up to N trivially copyable T in place (on the stack), the rest on the heap. Slots are never
/// initialised before they are written: value-initialising 32 poses costs more than a whole
/// 10-link walk, and even default member initialisers per link are measurable on the hot path.
template <typename T, std::size_t N>
class StackVector {
  // Implicit-lifetime types: writing one into the byte storage begins its lifetime (C++20).
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T> &&
                (std::is_aggregate_v<T> || std::is_scalar_v<T>));

 public:
  StackVector() = default;
  StackVector(const StackVector&) = delete;
  StackVector& operator=(const StackVector&) = delete;

  FRAMEGRAPH_HOT_INLINE void push_back(const T& value) {
    if (size_ < N) {
      new (inline_data() + size_) T(value);
    } else {
      overflow_.push_back(value);
    }
    ++size_;
  }
  /// A new last element whose fields the caller must write before reading them (in place: copies
  /// of a just-written sample stall store forwarding). Valid until the next push_back/Append.
  FRAMEGRAPH_HOT_INLINE T* Append() {
    T* slot = size_ < N ? inline_data() + size_ : &overflow_.emplace_back();
    ++size_;
    return slot;
  }
  /// Append(), also giving the element before the new one (nullptr if there is none): for a
  /// running product, one size check per link instead of a second one in operator[]. Both are
  /// valid until the next push_back/Append.
  FRAMEGRAPH_HOT_INLINE T* Append(const T** previous) {
    if (size_ < N) {
      T* slot = inline_data() + size_;
      *previous = size_ == 0 ? nullptr : slot - 1;
      ++size_;
      return slot;
    }
    T* slot = &overflow_.emplace_back();
    *previous = size_ == N ? inline_data() + (N - 1) : slot - 1;  // the overflow is contiguous
    ++size_;
    return slot;
  }
  void pop_back() {
    FRAMEGRAPH_ASSERT(size_ > 0);
    if (size_ > N) overflow_.pop_back();
    --size_;
  }
  std::size_t size() const { return size_; }
  FRAMEGRAPH_HOT_INLINE const T& operator[](std::size_t i) const {
    FRAMEGRAPH_ASSERT(i < size_);
    return i < N ? inline_data()[i] : overflow_[i - N];
  }
  /// Index of the first element equal to `value`, or size() if there is none.
  FRAMEGRAPH_HOT_INLINE std::size_t find(const T& value) const {
    const std::size_t in_place = std::min(size_, N);
    for (std::size_t i = 0; i < in_place; ++i) {
      if (inline_data()[i] == value) return i;
    }
    for (std::size_t i = 0; i < overflow_.size(); ++i) {
      if (overflow_[i] == value) return N + i;
    }
    return size_;
  }

 private:
  T* inline_data() { return std::launder(reinterpret_cast<T*>(bytes_)); }
  const T* inline_data() const { return std::launder(reinterpret_cast<const T*>(bytes_)); }

  alignas(T) unsigned char bytes_[sizeof(T) * N];
  std::vector<T> overflow_;
  std::size_t size_ = 0;
};

/// Chains up to this deep walk without touching the heap.
inline constexpr std::size_t kInlineDepth = 32;

template <typename Table>
class GraphWalker {
 public:
  using FramePtr = decltype(std::declval<const Table&>().Get(FrameId{}));
  using FrameT = std::remove_cvref_t<decltype(*std::declval<FramePtr>())>;

  explicit GraphWalker(const Table& table) : table_(table) {}

  struct WalkFailure {
    Error error;
    std::int64_t link_newest_ns = 0;  ///< for a past extrapolation: the failing link's newest stamp
  };

  // ---------------------------------------------------------------- readers (hold an EpochGuard)

  std::string AllFramesAsString() const {
    std::string out;
    const FrameId end = table_.end_id();
    for (FrameId id = 1; id < end; ++id) {
      FramePtr f = table_.Get(id);
      if (f == nullptr || !f->has_cache()) continue;
      const internal::LatestMeta m = f->ReadLatest();
      const FramePtr p = m.parent == kNoFrame ? FramePtr{} : table_.Get(m.parent);
      out += StrCat("Frame ", f->name(), " exists with parent ", p != nullptr ? p->name() : std::string_view("NO_PARENT"), ".\n");
    }
    return out;
  }

  Error LoopError() const {
    return Error{ErrorCode::kLookup,
                 "The tf tree is invalid because it contains a loop.\n" + AllFramesAsString() + "\n",
                 ExtrapolationKind::kNone};
  }

  static Error ConnectivityError(const FrameT& target, const FrameT& source) {
    return Error{ErrorCode::kConnectivity,
                 StrCat("Could not find a connection between '", target.name(), "' and '", source.name(),
                        "' because they are not part of the same tree.Tf has two or more unconnected trees."),
                 ExtrapolationKind::kNone};
  }

  /// What an extrapolation error says about the link that failed (a LinkRead without its pose).
  struct ReadFailure {
    LinkRead::Status status = LinkRead::Status::kOk;
    std::int64_t oldest_ns = 0;
    std::int64_t newest_ns = 0;
  };

  static WalkFailure ExtrapolationError(const ReadFailure& r, std::int64_t t_ns, const FrameT& target,
                                        const FrameT& source) {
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
    w.error.message += StrCat(", when looking up transform from frame [", source.name(), "] to frame [",
                              target.name(), "]");
    return w;
  }

  // ---------------------------------------------------------------- the walk

  /// How reading one link went, as the walk needs it.
  struct LinkStep {
    enum Kind : std::uint8_t {
      kUp,      ///< the link was read: go on to `parent`
      kTop,     ///< the frame has no parent (a root, or no data at all): its chain ends here
      kFailed,  ///< the frame has data, but not at the accumulator's time: the chain ends here
    };
    Kind kind = kTop;
    FrameId parent = kNoFrame;
  };

  /// The one tree walk (tf2's walkToTopParent, ROS 2), for target != source:
  ///  1. From the source up to its chain's top (a root, a frame without data, or the first link
  ///     `acc` cannot read), remembering each frame: chain[k] is the frame k links above the
  ///     source. Reaching the target on the way ends the walk (the target is an ancestor).
  ///  2. From the target up to the first frame on that chain: the common ancestor, chain[k]
  ///     (k == 0: the source itself is an ancestor of the target).
  /// Links above the common ancestor are read (to find it) but never used, so the result and the
  /// latest common time depend only on the links of the path, as tf2's getLatestCommonTime.
  /// Errors, as tf2: a loop (deeper than kMaxGraphDepth); a failed link on the target's side; the
  /// source side's failed link if the chains never met, else connectivity.
  ///
  /// Accumulator: LinkStep Source(const FrameT&) / Target(const FrameT&) read one link of each side
  /// (and keep what they need); TargetIsAncestor() and Meet(k) say how the chains met;
  /// SourceFailure() / TargetFailure() describe a failed link (called only after a kFailed).
  template <typename Accumulator>
  bool Walk(const FrameT& target, const FrameT& source, Accumulator& acc, WalkFailure* fail) const {
    StackVector<FrameId, kInlineDepth> chain;
    FrameId frame = source.id();
    bool source_failed = false;
    int depth = 0;
    for (;;) {
      if (frame == target.id()) {
        acc.TargetIsAncestor();
        return true;
      }
      chain.push_back(frame);
      FramePtr f = table_.Get(frame);
      if (f == nullptr) break;  // removed by RemoveStaleFrames: the chain ends at its id
      const LinkStep step = acc.Source(*f);
      if (step.kind == LinkStep::kTop) break;
      if (step.kind == LinkStep::kFailed) {
        source_failed = true;
        break;
      }
      frame = step.parent;
      if (++depth > kMaxGraphDepth) {
        fail->error = LoopError();
        return false;
      }
    }
    frame = target.id();
    depth = 0;
    for (;;) {
      if (const std::size_t k = chain.find(frame); k != chain.size()) {
        acc.Meet(k);
        return true;
      }
      FramePtr f = table_.Get(frame);
      if (f == nullptr) break;
      const LinkStep step = acc.Target(*f);
      if (step.kind == LinkStep::kTop) break;
      if (step.kind == LinkStep::kFailed) {
        *fail = acc.TargetFailure(target, source);
        return false;
      }
      frame = step.parent;
      if (++depth > kMaxGraphDepth) {
        fail->error = LoopError();
        return false;
      }
    }
    if (source_failed) {
      *fail = acc.SourceFailure(target, source);
    } else {
      fail->error = ConnectivityError(target, source);
    }
    return false;
  }

  /// Reads every link at one time t: tf2's TransformAccum (kCompose) or CanTransformAccum.
  /// Composes on the fly, straight into per-step slots on the source side (the chains may meet at
  /// any k), X_T = X_{frame reached}_T on the target side. The first link of a side is copied, not
  /// composed with the identity: the same numbers (but for the sign of a zero), half the work.
  template <bool kCompose>
  class AtTime {
   public:
    explicit AtTime(std::int64_t t_ns) : t_ns_(t_ns) {}

    FRAMEGRAPH_HOT_INLINE LinkStep Source(const FrameT& f) {
      const LinkRead r = f.template ReadAt<kCompose>(t_ns_);
      if (r.status != LinkRead::Status::kOk) return Fail(r, &source_failure_);
      if constexpr (kCompose) {
        const Pose* X_prev;
        Pose* X_next = X_S_up_to_.Append(&X_prev);
        *X_next = X_prev == nullptr ? r.X_PC : internal::Compose(r.X_PC, *X_prev);
      }
      return {LinkStep::kUp, r.parent};
    }
    FRAMEGRAPH_HOT_INLINE LinkStep Target(const FrameT& f) {
      const LinkRead r = f.template ReadAt<kCompose>(t_ns_);
      if (r.status != LinkRead::Status::kOk) return Fail(r, &target_failure_);
      if constexpr (kCompose) {
        Pose& X_T = X_T_.get();
        X_T = target_links_++ == 0 ? r.X_PC : internal::Compose(r.X_PC, X_T);
      }
      return {LinkStep::kUp, r.parent};
    }
    void TargetIsAncestor() {
      if constexpr (kCompose) X_TS_.get() = X_S_up_to_[X_S_up_to_.size() - 1];  // target != source: >= 1 link
    }
    void Meet(std::size_t k) {
      if constexpr (kCompose) {
        // X_TS = X_TC * X_CS with C = chain[k]; X_CS is the identity when C is the source.
        // target_links_ >= 1 here: the target is not on the source's chain.
        const Pose X_TC = internal::Inverse(X_T_.get());
        X_TS_.get() = k == 0 ? X_TC : internal::Compose(X_TC, X_S_up_to_[k - 1]);
      }
    }
    WalkFailure SourceFailure(const FrameT& target, const FrameT& source) const {
      return ExtrapolationError(source_failure_.get(), t_ns_, target, source);
    }
    WalkFailure TargetFailure(const FrameT& target, const FrameT& source) const {
      return ExtrapolationError(target_failure_.get(), t_ns_, target, source);
    }

    /// After a successful walk (TargetIsAncestor or Meet wrote it).
    const Pose& X_TS() const { return X_TS_.get(); }

   private:
    static LinkStep Fail(const LinkRead& r, Uninitialized<ReadFailure>* failure) {
      if (r.status == LinkRead::Status::kNoCache) return {LinkStep::kTop, kNoFrame};
      failure->get() = ReadFailure{r.status, r.oldest_ns, r.newest_ns};
      return {LinkStep::kFailed, kNoFrame};
    }

    // Written before they are read (Uninitialized, as the walk's stack vectors: a default Pose is
    // 7 stores, and a walk constructs its accumulator on every lookup).
    const std::int64_t t_ns_;
    StackVector<Pose, kCompose ? kInlineDepth : 1> X_S_up_to_;  ///< [k - 1]: X_{chain[k]}_S
    Uninitialized<Pose> X_T_;  ///< once target_links_ > 0
    std::size_t target_links_ = 0;
    Uninitialized<Pose> X_TS_;
    Uninitialized<ReadFailure> source_failure_;  ///< after Source gave kFailed
    Uninitialized<ReadFailure> target_failure_;  ///< after Target gave kFailed
  };

  /// Reads every link's newest sample: tf2's getLatestCommonTime. With kCompose it also composes
  /// those samples on the fly, as AtTime does (per-step slots on the source side, X_T on the
  /// target side), so that when the newest samples agree on the common time (the usual case) the
  /// latest lookup has its answer without a second walk. Composing while walking, rather than
  /// keeping the samples and composing after the walk, lets the CPU overlap the composition
  /// (a chain of dependent multiplications) with the walk's dependent loads; the operations and
  /// their order are the same, so are the bits.
  template <bool kCompose>
  class Latest {
   public:
    FRAMEGRAPH_HOT_INLINE LinkStep Source(const FrameT& f) {
      // A plain local, not Uninitialized: g++ then keeps its fields in registers (the default
      // member initialisers are dead stores it drops), not a copy in memory per link.
      NewestRead r;
      f.ReadNewest(&r);  // writes every field when it finds a sample, else only parent = kNoFrame
      if (r.parent == kNoFrame) return {LinkStep::kTop, kNoFrame};
      // The running range of the source side's dynamic stamps: when the target turns out to be
      // on the source's chain (the common case) the path is exactly these links.
      if (!r.is_static) src_range_.Add(r.stamp_ns);
      if constexpr (kCompose) {
        // The stamp and the running product in one element: one size check per link, not two.
        const SourceStep* prev;
        SourceStep* step = src_.Append(&prev);
        step->link = LinkStamp{r.stamp_ns, r.is_static};
        step->X_S = prev == nullptr ? r.X_PC : internal::Compose(r.X_PC, prev->X_S);
      } else {
        src_.push_back(LinkStamp{r.stamp_ns, r.is_static});
      }
      return {LinkStep::kUp, r.parent};
    }
    FRAMEGRAPH_HOT_INLINE LinkStep Target(const FrameT& f) {
      NewestRead r;  // as in Source
      f.ReadNewest(&r);
      if (r.parent == kNoFrame) return {LinkStep::kTop, kNoFrame};
      tgt_stamps_.push_back(LinkStamp{r.stamp_ns, r.is_static});
      if constexpr (kCompose) {
        Pose& X_T = X_T_.get();
        X_T = tgt_stamps_.size() == 1 ? r.X_PC : internal::Compose(r.X_PC, X_T);
      }
      return {LinkStep::kUp, r.parent};
    }
    void TargetIsAncestor() {
      used_src_ = src_.size();
      used_tgt_ = 0;
      range_ = src_range_;
    }
    void Meet(std::size_t k) {
      used_src_ = k;
      used_tgt_ = tgt_stamps_.size();
      range_ = StampRange{};
      for (std::size_t i = 0; i < used_src_; ++i) {
        const LinkStamp& link = StampOf(src_[i]);
        if (!link.is_static) range_.Add(link.stamp_ns);
      }
      for (std::size_t i = 0; i < used_tgt_; ++i) {
        if (!tgt_stamps_[i].is_static) range_.Add(tgt_stamps_[i].stamp_ns);
      }
    }
    WalkFailure SourceFailure(const FrameT&, const FrameT&) const { return Unreachable(); }
    WalkFailure TargetFailure(const FrameT&, const FrameT&) const { return Unreachable(); }

    /// The minimum newest stamp over the dynamic links of the path; nullopt if all are static.
    /// (By kind, not by stamp value: a dynamic sample stamped 0 is a time like any other.)
    std::optional<std::int64_t> CommonTime() const {
      if (range_.empty()) return std::nullopt;
      return range_.min;
    }
    /// True if every dynamic link of the path has its newest sample at the common time (all
    /// newest stamps equal: the usual case when a chain is published at one rate). A walk at that
    /// time would read exactly these samples, so ComposeNewest() is the answer.
    bool NewestSamplesAgree() const { return range_.min == range_.max; }
    /// X_TS from the newest samples of the path (kCompose only). Precondition: the walk met
    /// (target != source, so the path has at least one link).
    Pose ComposeNewest() const {
      static_assert(kCompose);
      // X_{chain[k]}_S is src_[k - 1].X_S; X_T_ is X_{top of the target's links}_T.
      if (used_tgt_ == 0) return src_[used_src_ - 1].X_S;
      const Pose X_TC = internal::Inverse(X_T_.get());
      if (used_src_ == 0) return X_TC;
      return internal::Compose(X_TC, src_[used_src_ - 1].X_S);
    }

   private:
    /// Smallest and largest of some stamps; empty (min > max) before the first.
    struct StampRange {
      std::int64_t min = std::numeric_limits<std::int64_t>::max();
      std::int64_t max = std::numeric_limits<std::int64_t>::min();
      void Add(std::int64_t t) {
        min = std::min(min, t);
        max = std::max(max, t);
      }
      bool empty() const { return min > max; }
    };
    /// A link's newest stamp, and whether it is static (then its stamp counts for no time).
    struct LinkStamp {
      std::int64_t stamp_ns;
      bool is_static;
    };
    /// Source link i (of chain[i]) with kCompose: its stamp and X_S, X_{chain[i + 1]}_S.
    struct ComposedStep {
      LinkStamp link;
      Pose X_S;
    };
    using SourceStep = std::conditional_t<kCompose, ComposedStep, LinkStamp>;
    static const LinkStamp& StampOf(const SourceStep& step) {
      if constexpr (kCompose) {
        return step.link;
      } else {
        return step;
      }
    }

    static WalkFailure Unreachable() {
      FRAMEGRAPH_ASSERT(false);  // reading a newest sample never fails
      return {};
    }

    StackVector<SourceStep, kInlineDepth> src_;  ///< [i]: link of chain[i]
    StackVector<LinkStamp, kInlineDepth> tgt_stamps_;
    Uninitialized<Pose> X_T_;  ///< once tgt_stamps_ is not empty (a default Pose is 7 stores per walk)
    std::size_t used_src_ = 0;
    std::size_t used_tgt_ = 0;
    StampRange src_range_;  ///< over every source link read so far
    StampRange range_;      ///< over the links of the path, once the chains met
  };

  /// The latest common time of (target, source), target != source: nullopt if every link of the
  /// path is static.
  bool LatestCommonTime(const FrameT& target, const FrameT& source, std::optional<std::int64_t>* t_ns,
                        WalkFailure* fail) const {
    Latest<false> latest;
    if (!Walk(target, source, latest, fail)) return false;
    *t_ns = latest.CommonTime();
    return true;
  }

  /// Walks (target, source), target != source, at `time`. On success *t_ns is the resolved time
  /// (for Latest(): the latest common time, 0 if every link is static) and, with kCompose, *X_TS
  /// the transform.
  template <bool kCompose>
  bool WalkAt(const FrameT& target, const FrameT& source, QueryTime time, std::int64_t* t_ns, Pose* X_TS,
              WalkFailure* fail) const {
    if (!time.is_latest()) {
      AtTime<kCompose> at(ToNanoseconds(time.time()));
      if (!Walk(target, source, at, fail)) return false;
      if constexpr (kCompose) *X_TS = at.X_TS();
      *t_ns = ToNanoseconds(time.time());
      return true;
    }
    for (int attempt = 0;; ++attempt) {
      Latest<kCompose> latest;
      if (!Walk(target, source, latest, fail)) return false;
      const std::int64_t t = latest.CommonTime().value_or(0);
      if (latest.NewestSamplesAgree()) {
        if constexpr (kCompose) *X_TS = latest.ComposeNewest();
        *t_ns = t;
        return true;
      }
      AtTime<kCompose> at(t);
      if (Walk(target, source, at, fail)) {
        if constexpr (kCompose) *X_TS = at.X_TS();
        *t_ns = t;
        return true;
      }
      // A reader does not stop the writer: the data at the resolved time may have been pruned
      // before the second walk reached it if this thread stalled for a whole cache_time. Then the
      // latest common time has moved on: resolve it again.
      if (fail->error.extrapolation != ExtrapolationKind::kPast || attempt >= 3) return false;
    }
  }

  // ---------------------------------------------------------------- readers: entry points

  /// lookupTransform's validateFrameId. The fast path is inline, its texts out of line
  /// (LookupNameError): a lookup validates two names.
  FRAMEGRAPH_HOT_INLINE FramePtr ValidateForLookup(std::string_view name, const char* arg, Error* err) const {
    if (!name.empty() && name.front() != '/') {
      FramePtr f = table_.Find(name);
      if (f != nullptr) return f;
    }
    *err = LookupNameError(name, arg);
    return nullptr;
  }
  /// Why ValidateForLookup refused `name`: empty, a leading '/', or unknown (checked in that order).
  [[gnu::cold, gnu::noinline]] static Error LookupNameError(std::string_view name, const char* arg) {
    if (name.empty()) {
      return InvalidArgument(std::string("Invalid argument \"\" passed to lookupTransform argument ") + arg +
                             " - in tf2 frame_ids cannot be empty");
    }
    if (name.front() == '/') {
      return InvalidArgument("Invalid argument " + QuotedName(name) + " passed to lookupTransform argument " + arg +
                             " - in tf2 frame_ids cannot start with a '/'");
    }
    return Error{ErrorCode::kLookup, QuotedName(name) + " passed to lookupTransform argument " + arg + " does not exist. ",
                 ExtrapolationKind::kNone};
  }

  /// canTransform's id check (ROS 2 texts).
  FramePtr ValidateForCan(std::string_view name, const char* arg, Error* err) const {
    const char* reason = nullptr;
    FramePtr f = nullptr;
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
      *err = Error{code,
                   "Invalid frame ID " + QuotedName(name) + " passed to canTransform argument " + arg + " - " + reason,
                   ExtrapolationKind::kNone};
    }
    return f;
  }

  Result<StampedTransform> Lookup(std::string_view target, std::string_view source, QueryTime time) const {
    if (target == source) {
      // tf2: identity without validation; for the latest, the frame's own latest stamp.
      StampedTransform out;
      if (!time.is_latest()) {
        out.stamp = time.time();
      } else if (const FramePtr f = table_.Find(target); f != nullptr) {
        out.stamp = FromNanoseconds(f->ReadLatest().stamp_ns);
      }
      return out;
    }
    WalkFailure fail;  // its error is the validation's too: one Error (a std::string) per lookup
    FramePtr tf = ValidateForLookup(target, "target_frame", &fail.error);
    if (tf == nullptr) return std::move(fail.error);
    FramePtr sf = ValidateForLookup(source, "source_frame", &fail.error);
    if (sf == nullptr) return std::move(fail.error);
    std::int64_t t = 0;
    Uninitialized<Pose> X_TS;  // WalkAt writes it when it succeeds
    if (!WalkAt<true>(*tf, *sf, time, &t, &X_TS.get(), &fail)) return std::move(fail.error);
    return StampedTransform{FromNanoseconds(t), ToRigid(X_TS.get())};
  }

  Status CanTransformFrames(const FrameT& target, const FrameT& source, QueryTime time, WalkFailure* fail) const {
    if (target.id() == source.id()) return Ok{};
    std::int64_t t = 0;
    if (!WalkAt<false>(target, source, time, &t, nullptr, fail)) return fail->error;
    return Ok{};
  }

  Result<StampedTransform> LookupTimeTravel(std::string_view target, QueryTime target_time, std::string_view source,
                                            QueryTime source_time, std::string_view fixed) const {
    Error err;
    if (ValidateForLookup(target, "target_frame", &err) == nullptr) return err;
    if (ValidateForLookup(source, "source_frame", &err) == nullptr) return err;
    if (ValidateForLookup(fixed, "fixed_frame", &err) == nullptr) return err;
    Result<StampedTransform> X_FS = Lookup(fixed, source, source_time);
    if (!X_FS.ok()) return std::move(X_FS).error();
    Result<StampedTransform> X_TF = Lookup(target, fixed, target_time);
    if (!X_TF.ok()) return std::move(X_TF).error();
    return StampedTransform{X_TF->stamp, X_TF->X_target_source * X_FS->X_target_source};
  }

  Status CanTransform(std::string_view target, std::string_view source, QueryTime time) const {
    if (target == source) return Ok{};
    Error err;
    FramePtr tf = ValidateForCan(target, "target_frame", &err);
    if (tf == nullptr) return err;
    FramePtr sf = ValidateForCan(source, "source_frame", &err);
    if (sf == nullptr) return err;
    WalkFailure fail;
    return CanTransformFrames(*tf, *sf, time, &fail);
  }

  /// Time travel's can-transform: (target at target_time, fixed) and (fixed, source at source_time).
  Status CanTransform(std::string_view target, QueryTime target_time, std::string_view source, QueryTime source_time,
                      std::string_view fixed) const {
    Error err;
    const FramePtr tf = ValidateForCan(target, "target_frame", &err);
    if (tf == nullptr) return err;
    const FramePtr sf = ValidateForCan(source, "source_frame", &err);
    if (sf == nullptr) return err;
    const FramePtr ff = ValidateForCan(fixed, "fixed_frame", &err);
    if (ff == nullptr) return err;
    WalkFailure fail;
    if (Status s = CanTransformFrames(*tf, *ff, target_time, &fail); !s.ok()) return s;
    return CanTransformFrames(*ff, *sf, source_time, &fail);
  }

 private:
  const Table& table_;
};

}  // namespace framegraph::core::internal
