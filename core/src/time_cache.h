#pragma once

// Per-frame sample storage of the frame graph: a seqlock over a contiguous, time-sorted ring
// buffer. One writer at a time (the graph's writer mutex); any number of lock-free readers.
//
// Reader protocol: load seq (acquire); if odd, retry; read through std::atomic relaxed loads;
// acquire fence; re-load seq; retry if it changed. Every index a reader computes is masked into
// the buffer, so a torn read can give wrong values (then discarded) but never touches memory out
// of bounds. The buffer itself is swapped on growth and retired through EpochDomain, so a reader
// (which holds an EpochGuard) can always dereference the pointer it loaded.
//
// Writer protocol: seq += 1 (odd), release fence, relaxed stores, seq += 1 (even, release).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "epoch.h"
#include "framegraph/core/assert.h"
#include "framegraph/core/frame_id.h"
#include "framegraph/core/time.h"
#include "hot_path.h"
#include "pose_math.h"

namespace framegraph::core::internal {

/// Values per sample: p(3), q wxyz(4), and the slerp angle to the next newer sample carrying the
/// short-path sign (SlerpSegment::Packed). One double, not the whole SlerpSegment: a sample is
/// then 80 bytes instead of 104, which keeps a frame's history smaller than tf2's (88 bytes per
/// sample in its std::list), at the price of one polynomial sin/cos per interpolated lookup.
inline constexpr int kSampleValues = 8;
inline constexpr int kPoseValues = 7;  ///< v[0, 7): p(3), q wxyz(4)
inline constexpr int kSegmentValue = 7;

/// dst[i] = src[i] (relaxed loads) for i < N, unrolled. g++ -O2 leaves some of these short loops
/// of atomic loads rolled (five instructions per value, against two unrolled), and they run on
/// every link of every walk: a 10-link interpolated lookup spent 800 instructions in two of them.
template <std::size_t... I>
FRAMEGRAPH_HOT_INLINE void LoadRelaxedEach(const std::atomic<double>* src, double* dst, std::index_sequence<I...>) {
  ((dst[I] = src[I].load(std::memory_order_relaxed)), ...);
}
template <std::size_t N>
FRAMEGRAPH_HOT_INLINE void LoadRelaxed(const std::atomic<double>* src, double* dst) {
  LoadRelaxedEach(src, dst, std::make_index_sequence<N>{});
}

/// A plain copy of one sample.
struct Sample {
  std::int64_t stamp_ns = 0;
  FrameId parent = kNoFrame;
  double v[kSampleValues] = {0, 0, 0, 1, 0, 0, 0, 0};

  FRAMEGRAPH_HOT_INLINE const double* p() const { return v; }
  FRAMEGRAPH_HOT_INLINE const double* q() const { return v + 3; }
  FRAMEGRAPH_HOT_INLINE SlerpSegment segment() const { return SlerpSegment::Unpack(v[kSegmentValue]); }
};

/// The shared form of a sample: every field atomic, accessed relaxed under the seqlock.
struct SampleSlot {
  std::atomic<std::int64_t> stamp_ns{0};
  std::atomic<FrameId> parent{kNoFrame};
  std::atomic<double> v[kSampleValues] = {};

  FRAMEGRAPH_HOT_INLINE void Load(Sample& s) const {
    s.stamp_ns = stamp_ns.load(std::memory_order_relaxed);
    s.parent = parent.load(std::memory_order_relaxed);
    LoadRelaxed<kSampleValues>(v, s.v);
  }
  FRAMEGRAPH_HOT_INLINE void LoadPose(Pose* out) const {
    LoadRelaxed<3>(v, out->p);
    LoadRelaxed<4>(v + 3, out->q);
  }
  void Store(const Sample& s) {
    stamp_ns.store(s.stamp_ns, std::memory_order_relaxed);
    parent.store(s.parent, std::memory_order_relaxed);
    for (int i = 0; i < kSampleValues; ++i) v[i].store(s.v[i], std::memory_order_relaxed);
  }
};

/// Ring buffer of samples, oldest at `head`. Capacity is a power of two.
struct SampleBuffer {
  explicit SampleBuffer(std::uint32_t capacity)
      : capacity_(capacity), mask(capacity - 1), slots(std::make_unique<SampleSlot[]>(capacity)) {
    // Readers mask every index with `mask`; that keeps them in bounds only for a power of two.
    FRAMEGRAPH_DEMAND(capacity != 0 && (capacity & (capacity - 1)) == 0);
  }
  std::uint32_t capacity() const { return capacity_; }
  FRAMEGRAPH_HOT_INLINE const SampleSlot& at(std::uint32_t first, std::uint32_t i) const { return slots[(first + i) & mask]; }
  SampleSlot& at(std::uint32_t first, std::uint32_t i) { return slots[(first + i) & mask]; }

  const std::uint32_t capacity_;
  const std::uint32_t mask;
  std::atomic<std::uint32_t> head{0};
  std::atomic<std::uint32_t> count{0};
  std::unique_ptr<SampleSlot[]> slots;
};

enum class CacheKind : std::uint8_t {
  kNone,     ///< only ever named as a parent: tf2's "no cache"
  kDynamic,  ///< a time cache (possibly empty after Clear)
  kStatic,   ///< one sample valid at all times
};

/// What reading one link at a time gave.
struct LinkRead {
  enum class Status : std::uint8_t { kOk, kNoCache, kEmpty, kSingleMismatch, kFuture, kPast };
  Status status = Status::kNoCache;
  FrameId parent = kNoFrame;
  std::int64_t oldest_ns = 0;  ///< for the error texts (kSingleMismatch: the only stamp)
  std::int64_t newest_ns = 0;
  Pose X_PC;
};

/// Latest stamp (0 for static) and parent of the newest sample (0 if none): tf2's
/// getLatestTimeAndParent.
struct LatestMeta {
  std::int64_t stamp_ns = 0;
  FrameId parent = kNoFrame;
};

/// The newest sample of a link, with its pose (for the latest-time fast path).
struct NewestRead {
  FrameId parent = kNoFrame;  ///< 0: no cache or empty
  std::int64_t stamp_ns = 0;
  bool is_static = false;
  Pose X_PC;
};

/// One frame. `id`, `name` and `hash` never change after publication; the rest is under the
/// seqlock (shared part) or the writer mutex (writer part).
class Frame {
 public:
  Frame(FrameId id, std::string name, std::uint64_t hash) : id_(id), hash_(hash), name_(std::move(name)) {}
  ~Frame() { delete buffer_.load(std::memory_order_relaxed); }
  Frame(const Frame&) = delete;
  Frame& operator=(const Frame&) = delete;

  FrameId id() const { return id_; }
  std::uint64_t hash() const { return hash_; }
  const std::string& name() const { return name_; }

  // ---- Readers (caller holds an EpochGuard) ----

  /// False for a frame only ever named as a parent (tf2's "no cache").
  bool has_cache() const { return kind_.load(std::memory_order_relaxed) != CacheKind::kNone; }

  /// tf2's TimeCache::getData (ROS 2) at exactly t_ns (a static frame ignores the time), with
  /// interpolation done outside the seqlock. Without kWithPose only the status, the parent and
  /// the stamps are filled in (canTransform needs no pose, so it skips the slerp).
  template <bool kWithPose = true>
  LinkRead ReadAt(std::int64_t t_ns) const;
  LatestMeta ReadLatest() const;
  /// The newest sample. Writes straight into *out (no intermediate copies: they stall store
  /// forwarding): every field when there is a sample, else only parent (kNoFrame), so *out need
  /// not be initialised.
  void ReadNewest(NewestRead* out) const;

  // ---- Writer (caller holds the writer mutex) ----
  CacheKind kind_w() const { return kind_.load(std::memory_order_relaxed); }
  std::uint32_t count_w() const;
  bool ReadLatestSample_w(Sample* out) const;
  bool ReadOldestSample_w(Sample* out) const;
  /// Inserts a dynamic sample with tf2's prune-then-old-data rule. Returns false on old data
  /// (nothing changed). A retired buffer, if any, is returned in *retired.
  bool InsertDynamic_w(const Sample& s, std::int64_t cache_time_ns, SampleBuffer** retired);
  void SetStatic_w(const Sample& s, SampleBuffer** retired);
  void Clear_w();

  std::string authority;     ///< writer-only
  SteadyTime last_arrival{};  ///< writer-only: when the latest accepted sample arrived

 private:
  void BeginWrite() {
    seq_.store(seq_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    ReleaseFence();
  }
  void EndWrite() { seq_.store(seq_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }
  /// Publishes a fresh buffer of `capacity` holding only `s` as a `kind` cache (a new frame, or a
  /// static/dynamic switch, which replaces the history as ROS 2 does). Returns the old buffer,
  /// which the caller retires.
  SampleBuffer* ReplaceWithSingleSample_w(const Sample& s, CacheKind kind, std::uint32_t capacity);
  void UpdateSegment_w(SampleBuffer& b, std::uint32_t head, std::uint32_t i, std::uint32_t count);
  /// Copies the ring's newest sample (or "none") into the newest_* mirror. Every write section
  /// calls it last, before EndWrite, so the mirror is always the ring's newest sample.
  void MirrorNewest_w();
  /// Debug check (FRAMEGRAPH_ASSERT): the ring holds at most its capacity, sorted by stamp.
  bool IsSortedAndBounded_w() const;

  const FrameId id_;
  const std::uint64_t hash_;
  const std::string name_;
  alignas(64) std::atomic<std::uint64_t> seq_{0};
  std::atomic<CacheKind> kind_{CacheKind::kNone};
  std::atomic<SampleBuffer*> buffer_{nullptr};
  // The newest sample again, beside the sequence counter, for ReadNewest (the latest lookup's
  // per-link read). Read from the ring, the next link's parent id sits at the end of a chain of
  // dependent loads (frame -> buffer -> head and count -> slot); here it is one load from the
  // frame, so the walk's next frame is found while this link's pose is still being composed.
  // newest_parent_ is kNoFrame when there is no sample (no cache, or emptied by Clear_w).
  std::atomic<FrameId> newest_parent_{kNoFrame};
  std::atomic<std::int64_t> newest_stamp_ns_{0};
  std::atomic<double> newest_pose_[kPoseValues] = {};  ///< p(3), q wxyz(4), as in a SampleSlot
};

}  // namespace framegraph::core::internal
