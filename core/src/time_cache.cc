#include "time_cache.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace framegraph::core::internal {

namespace {

inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

inline std::int64_t StampAt(const SampleBuffer& b, std::uint32_t head, std::uint32_t i) {
  return b.at(head, i).stamp_ns.load(std::memory_order_relaxed);
}

/// Largest i in [0, count-2] with stamp(i) <= t, given oldest < t < newest. First guesses from
/// the (usually near-uniform) spacing, then a short local walk, then binary search. Terminates and
/// stays in bounds even on torn data.
std::uint32_t FindBracket(const SampleBuffer& b, std::uint32_t head, std::uint32_t count, std::int64_t t,
                          std::int64_t oldest, std::int64_t newest) {
  const std::uint32_t last = count - 2;
  const double g = static_cast<double>(t - oldest) / static_cast<double>(newest - oldest) *
                   static_cast<double>(count - 1);
  std::uint32_t i = 0;
  if (g >= static_cast<double>(last)) {
    i = last;
  } else if (g > 0) {
    i = static_cast<std::uint32_t>(g);
  }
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

void CopyPose(const Sample& s, Pose* out) {
  for (int i = 0; i < 3; ++i) out->p[i] = s.v[i];
  for (int i = 0; i < 4; ++i) out->q[i] = s.v[3 + i];
}

}  // namespace

template <bool kWithPose>
LinkRead Frame::ReadAt(std::int64_t t_ns) const {
  using Status = LinkRead::Status;
  LinkRead r;
  Sample a;
  Sample b;
  int n = 0;
  for (;;) {
    const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
    if (s1 & 1U) {
      CpuRelax();
      continue;
    }
    n = 0;
    const SampleSlot* one = nullptr;
    r.status = Status::kOk;
    const CacheKind kind = kind_.load(std::memory_order_relaxed);
    const SampleBuffer* buf = buffer_.load(std::memory_order_acquire);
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
            buf->at(head, i).Load(a);
            buf->at(head, i + 1).Load(b);
            n = 2;
          } else {
            // The parent at t is the older sample's (tf2: no interpolation across a re-parenting).
            r.parent = buf->at(head, i).parent.load(std::memory_order_relaxed);
          }
        }
      }
    }
    if (one != nullptr) {
      r.parent = one->parent.load(std::memory_order_relaxed);
      if constexpr (kWithPose) one->LoadPose(&r.X_PC);
      n = 1;
    }
    AcquireFence();
    if (seq_.load(std::memory_order_relaxed) == s1) break;
  }
  if (n == 0) return r;
  if (n == 1) return r;
  r.parent = a.parent;
  if (a.parent != b.parent) {
    // One sample, or a change of parent between the two: the older sample, not interpolated.
    CopyPose(a, &r.X_PC);
    return r;
  }
  const double f = static_cast<double>(t_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  for (int i = 0; i < 3; ++i) r.X_PC.p[i] = a.v[i] + f * (b.v[i] - a.v[i]);
  SlerpWith(a.segment(), a.q(), b.q(), f, r.X_PC.q);
  return r;
}

template LinkRead Frame::ReadAt<true>(std::int64_t t_ns) const;
template LinkRead Frame::ReadAt<false>(std::int64_t t_ns) const;

LatestMeta Frame::ReadLatest() const {
  LatestMeta m;
  for (;;) {
    const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
    if (s1 & 1U) {
      CpuRelax();
      continue;
    }
    m = LatestMeta{};
    const CacheKind kind = kind_.load(std::memory_order_relaxed);
    const SampleBuffer* buf = buffer_.load(std::memory_order_acquire);
    if (kind != CacheKind::kNone && buf != nullptr) {
      std::uint32_t count = buf->count.load(std::memory_order_relaxed);
      if (count > buf->capacity()) count = buf->capacity();
      const std::uint32_t head = buf->head.load(std::memory_order_relaxed);
      if (count > 0) {
        const SampleSlot& s = buf->at(head, count - 1);
        m.parent = s.parent.load(std::memory_order_relaxed);
        m.stamp_ns = kind == CacheKind::kStatic ? 0 : s.stamp_ns.load(std::memory_order_relaxed);
      }
    }
    AcquireFence();
    if (seq_.load(std::memory_order_relaxed) == s1) break;
  }
  return m;
}

void Frame::ReadNewest(NewestRead* out) const {
  for (;;) {
    const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
    if (s1 & 1U) {
      CpuRelax();
      continue;
    }
    out->parent = kNoFrame;
    const CacheKind kind = kind_.load(std::memory_order_relaxed);
    const SampleBuffer* buf = buffer_.load(std::memory_order_acquire);
    if (kind != CacheKind::kNone && buf != nullptr) {
      std::uint32_t count = buf->count.load(std::memory_order_relaxed);
      if (count > buf->capacity()) count = buf->capacity();
      const std::uint32_t head = buf->head.load(std::memory_order_relaxed);
      if (count > 0) {
        const SampleSlot& slot = buf->at(head, count - 1);
        out->parent = slot.parent.load(std::memory_order_relaxed);
        out->stamp_ns = slot.stamp_ns.load(std::memory_order_relaxed);
        out->is_static = kind == CacheKind::kStatic;
        slot.LoadPose(&out->X_PC);
      }
    }
    AcquireFence();
    if (seq_.load(std::memory_order_relaxed) == s1) return;
  }
}

std::uint32_t Frame::count_w() const {
  const SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  return buf == nullptr ? 0 : buf->count.load(std::memory_order_relaxed);
}

bool Frame::ReadLatestSample_w(Sample* out) const {
  const SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  if (buf == nullptr) return false;
  const std::uint32_t count = buf->count.load(std::memory_order_relaxed);
  if (count == 0) return false;
  buf->at(buf->head.load(std::memory_order_relaxed), count - 1).Load(*out);
  return true;
}

bool Frame::ReadOldestSample_w(Sample* out) const {
  const SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  if (buf == nullptr) return false;
  if (buf->count.load(std::memory_order_relaxed) == 0) return false;
  buf->at(buf->head.load(std::memory_order_relaxed), 0).Load(*out);
  return true;
}

void Frame::UpdateSegment_w(SampleBuffer& b, std::uint32_t head, std::uint32_t i, std::uint32_t count) {
  if (i + 1 >= count) return;
  Sample s0;
  Sample s1;
  b.at(head, i).Load(s0);
  b.at(head, i + 1).Load(s1);
  b.at(head, i).v[kSegmentValue].store(MakeSlerpSegment(s0.q(), s1.q()).Packed(), std::memory_order_relaxed);
}

SampleBuffer* Frame::ReplaceWithSingleSample_w(const Sample& s, CacheKind kind, std::uint32_t capacity) {
  auto* nb = new SampleBuffer(capacity);
  nb->at(0, 0).Store(s);
  nb->count.store(1, std::memory_order_relaxed);
  SampleBuffer* old = buffer_.load(std::memory_order_relaxed);
  BeginWrite();
  buffer_.store(nb, std::memory_order_release);
  kind_.store(kind, std::memory_order_relaxed);
  EndWrite();
  return old;
}

bool Frame::InsertDynamic_w(const Sample& s, std::int64_t cache_time_ns, SampleBuffer** retired) {
  *retired = nullptr;
  SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  if (kind_.load(std::memory_order_relaxed) != CacheKind::kDynamic || buf == nullptr) {
    // New frame, or a static -> dynamic switch: the history is replaced (ROS 2 #151).
    *retired = ReplaceWithSingleSample_w(s, CacheKind::kDynamic, 16);
    return true;
  }
  std::uint32_t head = buf->head.load(std::memory_order_relaxed);
  std::uint32_t count = buf->count.load(std::memory_order_relaxed);
  // tf2 ROS 2 order: prune against the latest stamp before this insert, then reject old data.
  std::uint32_t drop = 0;
  bool old_data = false;
  if (count > 0) {
    const std::int64_t newest = StampAt(*buf, head, count - 1);
    while (drop < count && StampAt(*buf, head, drop) + cache_time_ns < newest) ++drop;
    old_data = s.stamp_ns < newest - cache_time_ns;
  }
  if (drop == 0 && old_data) return false;
  head += drop;
  count -= drop;
  std::uint32_t j = count;  // first index with stamp >= s.stamp_ns
  while (j > 0 && StampAt(*buf, head, j - 1) >= s.stamp_ns) --j;
  const bool exact = j < count && StampAt(*buf, head, j) == s.stamp_ns;
  FRAMEGRAPH_ASSERT(count <= buf->capacity() && j <= count);

  BeginWrite();
  buf->head.store(head & buf->mask, std::memory_order_relaxed);
  head &= buf->mask;
  buf->count.store(count, std::memory_order_relaxed);
  if (old_data) {
    EndWrite();
    return false;
  }
  if (exact) {
    buf->at(head, j).Store(s);  // the newest value at an existing stamp replaces it
  } else {
    if (count == buf->capacity()) {
      auto* nb = new SampleBuffer(buf->capacity() * 2);
      Sample tmp;
      for (std::uint32_t k = 0; k < count; ++k) {
        buf->at(head, k).Load(tmp);
        nb->at(0, k).Store(tmp);
      }
      nb->count.store(count, std::memory_order_relaxed);
      buffer_.store(nb, std::memory_order_release);
      *retired = buf;
      buf = nb;
      head = 0;
    }
    Sample tmp;
    for (std::uint32_t k = count; k > j; --k) {
      buf->at(head, k - 1).Load(tmp);
      buf->at(head, k).Store(tmp);
    }
    buf->at(head, j).Store(s);
    ++count;
    buf->count.store(count, std::memory_order_relaxed);
  }
  if (j > 0) UpdateSegment_w(*buf, head, j - 1, count);
  UpdateSegment_w(*buf, head, j, count);
  EndWrite();
  FRAMEGRAPH_ASSERT(IsSortedAndBounded_w());
  return true;
}

bool Frame::IsSortedAndBounded_w() const {
  const SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  if (buf == nullptr) return true;
  const std::uint32_t head = buf->head.load(std::memory_order_relaxed);
  const std::uint32_t count = buf->count.load(std::memory_order_relaxed);
  if (head >= buf->capacity() || count > buf->capacity()) return false;
  for (std::uint32_t i = 1; i < count; ++i) {
    // Strictly increasing: an insert at an existing stamp replaces that sample.
    if (StampAt(*buf, head, i - 1) >= StampAt(*buf, head, i)) return false;
  }
  return true;
}

void Frame::SetStatic_w(const Sample& s, SampleBuffer** retired) {
  *retired = nullptr;
  SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  if (kind_.load(std::memory_order_relaxed) != CacheKind::kStatic || buf == nullptr) {
    *retired = ReplaceWithSingleSample_w(s, CacheKind::kStatic, 1);
    return;
  }
  BeginWrite();
  buf->at(buf->head.load(std::memory_order_relaxed), 0).Store(s);
  EndWrite();
}

void Frame::Clear_w() {
  SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  if (kind_.load(std::memory_order_relaxed) != CacheKind::kDynamic || buf == nullptr) return;
  BeginWrite();
  buf->count.store(0, std::memory_order_relaxed);
  buf->head.store(0, std::memory_order_relaxed);
  EndWrite();
}

}  // namespace framegraph::core::internal
