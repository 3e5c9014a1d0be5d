#include "time_cache.h"

#include "ring_read.h"

namespace framegraph::core::internal {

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

void Frame::MirrorNewest_w() {
  Sample s;
  if (kind_.load(std::memory_order_relaxed) == CacheKind::kNone || !ReadLatestSample_w(&s)) {
    newest_parent_.store(kNoFrame, std::memory_order_relaxed);
    return;
  }
  newest_parent_.store(s.parent, std::memory_order_relaxed);
  newest_stamp_ns_.store(s.stamp_ns, std::memory_order_relaxed);
  for (int i = 0; i < kPoseValues; ++i) newest_pose_[i].store(s.v[i], std::memory_order_relaxed);
}

SampleBuffer* Frame::ReplaceWithSingleSample_w(const Sample& s, CacheKind kind, std::uint32_t capacity) {
  auto* nb = new SampleBuffer(capacity);
  nb->at(0, 0).Store(s);
  nb->count.store(1, std::memory_order_relaxed);
  SampleBuffer* old = buffer_.load(std::memory_order_relaxed);
  BeginWrite();
  buffer_.store(nb, std::memory_order_release);
  kind_.store(kind, std::memory_order_relaxed);
  MirrorNewest_w();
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
    MirrorNewest_w();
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
  MirrorNewest_w();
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
  MirrorNewest_w();
  EndWrite();
}

void Frame::Clear_w() {
  SampleBuffer* buf = buffer_.load(std::memory_order_relaxed);
  if (kind_.load(std::memory_order_relaxed) != CacheKind::kDynamic || buf == nullptr) return;
  BeginWrite();
  buf->count.store(0, std::memory_order_relaxed);
  buf->head.store(0, std::memory_order_relaxed);
  MirrorNewest_w();
  EndWrite();
}

}  // namespace framegraph::core::internal
