#pragma once

// The reads of one frame's time-sorted sample ring, over any ring storage: the FrameGraph's own
// SampleBuffer (time_cache.h) and a ring in a shared-memory segment (segment_layout.h). Each
// function is one *attempt* between the caller's two sequence-counter loads; the caller retries it
// when the counter moved. Every index is masked into the ring and every count clamped to its
// capacity, so an attempt over torn (or, in a segment, arbitrary) data gives wrong values, which
// the caller discards, but never reads outside the ring and always terminates.
//
// Ring provides: count and head (std::atomic<std::uint32_t>, read relaxed), capacity() (a power of
// two) and at(head, i) (the SampleSlot i places after head, masked).

#include <cstdint>
#include <new>
#include <type_traits>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "framegraph/core/assert.h"
#include "hot_path.h"
#include "pose_math.h"
#include "time_cache.h"

namespace framegraph::core::internal {

/// A spin-wait hint while a ring's writer is mid-write.
inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

/// hi − lo without signed overflow (arbitrary stamps in a torn or corrupt read must not be UB);
/// exactly hi − lo when that fits, as it always does for the stamps of one consistent ring.
FRAMEGRAPH_HOT_INLINE std::int64_t StampSpan(std::int64_t hi, std::int64_t lo) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo));
}

template <typename Ring>
FRAMEGRAPH_HOT_INLINE std::int64_t StampAt(const Ring& b, std::uint32_t head, std::uint32_t i) {
  return b.at(head, i).stamp_ns.load(std::memory_order_relaxed);
}

/// Largest i in [0, count-2] with stamp(i) <= t, given oldest < t < newest. First guesses from
/// the (usually near-uniform) spacing, then a short local walk, then binary search. Terminates and
/// stays in bounds even on torn data.
template <typename Ring>
FRAMEGRAPH_HOT_INLINE std::uint32_t FindBracket(const Ring& b, std::uint32_t head, std::uint32_t count, std::int64_t t, std::int64_t oldest,
                          std::int64_t newest) {
  const std::uint32_t last = count - 2;
  // Unsigned spans: t - oldest and newest - oldest are positive here (0 < offset < span), and may
  // exceed int64 only in a corrupt ring. The guess is offset * (count - 1) / span in integers: a
  // third of the instructions of the same guess in doubles (two conversions, a division, a
  // multiplication, a conversion back, range checks). If the product overflows (spans of weeks
  // over long rings), the guess is the spacing's: offset / (span / (count - 1)).
  const std::uint64_t offset = static_cast<std::uint64_t>(t) - static_cast<std::uint64_t>(oldest);
  const std::uint64_t span = static_cast<std::uint64_t>(newest) - static_cast<std::uint64_t>(oldest);
  std::uint64_t scaled = 0;
  std::uint64_t g = 0;
  if (!__builtin_mul_overflow(offset, std::uint64_t{count - 1}, &scaled)) {
    g = scaled / span;
  } else {
    const std::uint64_t spacing = span / (count - 1);
    g = spacing == 0 ? last : offset / spacing;
  }
  std::uint32_t i = g >= last ? last : static_cast<std::uint32_t>(g);
  for (int k = 0; k < 4; ++k) {
    if (StampAt(b, head, i) > t) {
      if (i == 0) break;
      --i;
      continue;
    }
    if (StampAt(b, head, i + 1) <= t) {
      if (i >= last) break;
      ++i;
      continue;
    }
    return i;
  }
  std::uint32_t lo = 0;
  std::uint32_t hi = count - 1;
  while (hi - lo > 1) {
    const std::uint32_t mid = lo + (hi - lo) / 2;
    if (StampAt(b, head, mid) <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  // The caller reads slots lo and lo + 1: both must be inside the ring's count, torn data or not.
  FRAMEGRAPH_ASSERT(lo <= last);
  return lo;
}

/// What one attempt of a read at a time gathered: the status and stamps in `r`, and the samples
/// still to interpolate (n == 2: a and b) or the pose already in r (n == 1).
struct LinkAttempt {
  LinkRead r;
  Sample a;
  Sample b;
  int n = 0;
};

/// Storage for a T that its user writes before reading, without running T's default member
/// initialisers: for a LinkAttempt (about 250 bytes) they are a memset on every link of every
/// walk, measurable on a 10-link lookup. T must be an implicit-lifetime type (an aggregate of
/// trivially copyable members), whose lifetime begins with the byte array's (C++20), as
/// StackVector's elements (graph_walk.h).
template <typename T>
class Uninitialized {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T> && std::is_aggregate_v<T>);

 public:
  Uninitialized() {}  // NOLINT: deliberately leaves bytes_ unwritten
  Uninitialized(const Uninitialized&) = delete;
  Uninitialized& operator=(const Uninitialized&) = delete;
  T& get() { return *std::launder(reinterpret_cast<T*>(bytes_)); }
  const T& get() const { return *std::launder(reinterpret_cast<const T*>(bytes_)); }

 private:
  alignas(T) unsigned char bytes_[sizeof(T)];
};

/// tf2's TimeCache::getData (ROS 2) at exactly t_ns (a static frame ignores the time), the part
/// under the sequence counter: no interpolation (FinishLinkRead does that outside).
/// Writes every field of at.r (the pose too: the identity when there is none), at.n, and at.a and
/// at.b when n == 2, so `at` may start uninitialised (Uninitialized).
template <bool kWithPose, typename Ring>
FRAMEGRAPH_HOT_INLINE void AttemptReadAt(CacheKind kind, const Ring* buf, std::int64_t t_ns, LinkAttempt& at) {
  using Status = LinkRead::Status;
  LinkRead& r = at.r;
  at.n = 0;
  const SampleSlot* one = nullptr;
  r.status = Status::kOk;
  r.parent = kNoFrame;
  r.oldest_ns = 0;
  r.newest_ns = 0;
  if (kind == CacheKind::kNone || buf == nullptr) {
    r.status = kind == CacheKind::kNone ? Status::kNoCache : Status::kEmpty;
  } else {
    std::uint32_t count = buf->count.load(std::memory_order_relaxed);
    if (count > buf->capacity()) count = buf->capacity();  // torn: the seq check rejects it
    const std::uint32_t head = buf->head.load(std::memory_order_relaxed);
    if (count == 0) {
      r.status = Status::kEmpty;
    } else if (kind == CacheKind::kStatic) {
      one = &buf->at(head, 0);
    } else if (count == 1) {
      const std::int64_t only = StampAt(*buf, head, 0);
      if (only == t_ns) {
        one = &buf->at(head, 0);
      } else {
        r.status = Status::kSingleMismatch;
        r.oldest_ns = r.newest_ns = only;
      }
    } else {
      const std::int64_t oldest = StampAt(*buf, head, 0);
      const std::int64_t newest = StampAt(*buf, head, count - 1);
      r.oldest_ns = oldest;
      r.newest_ns = newest;
      if (t_ns == newest) {
        one = &buf->at(head, count - 1);
      } else if (t_ns == oldest) {
        one = &buf->at(head, 0);
      } else if (t_ns > newest) {
        r.status = Status::kFuture;
      } else if (t_ns < oldest) {
        r.status = Status::kPast;
      } else {
        const std::uint32_t i = FindBracket(*buf, head, count, t_ns, oldest, newest);
        if (StampAt(*buf, head, i) == t_ns) {
          one = &buf->at(head, i);
        } else if constexpr (kWithPose) {
          buf->at(head, i).Load(at.a);
          buf->at(head, i + 1).Load(at.b);
          at.n = 2;
        } else {
          // The parent at t is the older sample's (tf2: no interpolation across a re-parenting).
          r.parent = buf->at(head, i).parent.load(std::memory_order_relaxed);
        }
      }
    }
  }
  if (one != nullptr) {
    r.parent = one->parent.load(std::memory_order_relaxed);
    if constexpr (kWithPose) {
      one->LoadPose(&r.X_PC);
    } else {
      r.X_PC = Pose{};
    }
    at.n = 1;
  } else if (at.n == 0) {
    r.X_PC = Pose{};  // no pose read (an error, or kWithPose false); FinishLinkRead fills n == 2
  }
}

/// The part of a read at a time after a consistent attempt: interpolation between a and b.
FRAMEGRAPH_HOT_INLINE LinkRead FinishLinkRead(const LinkAttempt& at, std::int64_t t_ns) {
  LinkRead r = at.r;
  if (at.n < 2) return r;
  const Sample& a = at.a;
  const Sample& b = at.b;
  r.parent = a.parent;
  if (a.parent != b.parent) {
    // A change of parent between the two: the older sample, not interpolated.
    for (int i = 0; i < 3; ++i) r.X_PC.p[i] = a.v[i];
    for (int i = 0; i < 4; ++i) r.X_PC.q[i] = a.v[3 + i];
    return r;
  }
  const double f = static_cast<double>(StampSpan(t_ns, a.stamp_ns)) / static_cast<double>(StampSpan(b.stamp_ns, a.stamp_ns));
  // Unrolled by hand: g++ -O2 keeps this loop rolled.
  r.X_PC.p[0] = a.v[0] + f * (b.v[0] - a.v[0]);
  r.X_PC.p[1] = a.v[1] + f * (b.v[1] - a.v[1]);
  r.X_PC.p[2] = a.v[2] + f * (b.v[2] - a.v[2]);
  SlerpWith(a.segment(), a.q(), b.q(), f, r.X_PC.q);
  return r;
}

/// Latest stamp (0 for static) and parent of the newest sample: one attempt.
template <typename Ring>
FRAMEGRAPH_HOT_INLINE void AttemptReadLatest(CacheKind kind, const Ring* buf, LatestMeta& m) {
  m = LatestMeta{};
  if (kind == CacheKind::kNone || buf == nullptr) return;
  std::uint32_t count = buf->count.load(std::memory_order_relaxed);
  if (count > buf->capacity()) count = buf->capacity();
  const std::uint32_t head = buf->head.load(std::memory_order_relaxed);
  if (count == 0) return;
  const SampleSlot& s = buf->at(head, count - 1);
  m.parent = s.parent.load(std::memory_order_relaxed);
  m.stamp_ns = kind == CacheKind::kStatic ? 0 : s.stamp_ns.load(std::memory_order_relaxed);
}

/// The newest sample, written straight into *out: one attempt.
template <typename Ring>
FRAMEGRAPH_HOT_INLINE void AttemptReadNewest(CacheKind kind, const Ring* buf, NewestRead* out) {
  out->parent = kNoFrame;
  if (kind == CacheKind::kNone || buf == nullptr) return;
  std::uint32_t count = buf->count.load(std::memory_order_relaxed);
  if (count > buf->capacity()) count = buf->capacity();
  const std::uint32_t head = buf->head.load(std::memory_order_relaxed);
  if (count == 0) return;
  const SampleSlot& slot = buf->at(head, count - 1);
  out->parent = slot.parent.load(std::memory_order_relaxed);
  out->stamp_ns = slot.stamp_ns.load(std::memory_order_relaxed);
  out->is_static = kind == CacheKind::kStatic;
  slot.LoadPose(&out->X_PC);
}

// ---- The graph's own frames (time_cache.h): each read is one consistent seqlock section. ----
// Defined here, inline, rather than in time_cache.cc: the walk (graph_walk.h) calls one per link,
// and inlined into it the reads' loads and the composition of the previous link overlap.

template <bool kWithPose>
FRAMEGRAPH_HOT_INLINE LinkRead Frame::ReadAt(std::int64_t t_ns) const {
  Uninitialized<LinkAttempt> storage;
  LinkAttempt& at = storage.get();
  for (;;) {
    const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
    if (s1 & 1U) {
      CpuRelax();
      continue;
    }
    AttemptReadAt<kWithPose>(kind_.load(std::memory_order_relaxed), buffer_.load(std::memory_order_acquire), t_ns, at);
    AcquireFence();
    if (seq_.load(std::memory_order_relaxed) == s1) break;
  }
  return FinishLinkRead(at, t_ns);
}

FRAMEGRAPH_HOT_INLINE LatestMeta Frame::ReadLatest() const {
  LatestMeta m;
  for (;;) {
    const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
    if (s1 & 1U) {
      CpuRelax();
      continue;
    }
    AttemptReadLatest(kind_.load(std::memory_order_relaxed), buffer_.load(std::memory_order_acquire), m);
    AcquireFence();
    if (seq_.load(std::memory_order_relaxed) == s1) break;
  }
  return m;
}

FRAMEGRAPH_HOT_INLINE void Frame::ReadNewest(NewestRead* out) const {
  for (;;) {
    const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
    if (s1 & 1U) {
      CpuRelax();
      continue;
    }
    // From the mirror (time_cache.h), not the ring: the same sample, fewer dependent loads.
    out->parent = newest_parent_.load(std::memory_order_relaxed);
    if (out->parent != kNoFrame) {
      out->stamp_ns = newest_stamp_ns_.load(std::memory_order_relaxed);
      out->is_static = kind_.load(std::memory_order_relaxed) == CacheKind::kStatic;
      LoadRelaxed<3>(newest_pose_, out->X_PC.p);
      LoadRelaxed<4>(newest_pose_ + 3, out->X_PC.q);
    }
    AcquireFence();
    if (seq_.load(std::memory_order_relaxed) == s1) return;
  }
}

}  // namespace framegraph::core::internal
