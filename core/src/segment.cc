// The frame-graph segment: its writer (the mirror of a FrameGraph) and its reader (SegmentView),
// see framegraph/core/segment.h and segment_layout.h.
//
// Reader safety, the rules every function below keeps:
//  - the geometry is validated once (SegmentView::Open) against the mapping's size, and every
//    address is computed from it: an id is checked against max_frames (and frames_used) before
//    its slot is touched, a name length against max_name_bytes, an authority length against
//    kMaxAuthorityBytes, ring indices masked by ring_read.h;
//  - every loop is bounded: name probes by names_capacity, seqlock retries by kMaxTornRetries, the
//    walk by kMaxGraphDepth (graph_walk.h);
//  - a value no writer could have stored (a non-unit quaternion, a non-finite number, a slot id
//    out of range in the name table) marks the call unreliable: the caller then asks the service.
#include "framegraph/core/segment.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>

#include "epoch.h"
#include "frame_table.h"
#include "graph_walk.h"
#include "pose_math.h"
#include "ring_read.h"
#include "segment_layout.h"

namespace framegraph::core {

using internal::CacheKind;
using internal::Sample;
using internal::SampleSlot;
using internal::SegmentGeometry;
using internal::SegmentHeader;
using internal::SlotHead;

namespace {

constexpr std::size_t kMaxSegmentBytes = std::size_t{16} << 30;

std::uint32_t NamesCapacity(std::uint32_t max_frames) {
  std::uint32_t c = 16;
  while (c <= 2ULL * max_frames) c *= 2;
  return c;
}

}  // namespace

namespace internal {

SegmentGeometry GeometryFor(const SegmentCapacity& capacity) {
  SegmentGeometry g;
  g.max_frames = capacity.max_frames;
  g.history = capacity.history;
  g.max_name_bytes = capacity.max_name_bytes;
  g.names_capacity = NamesCapacity(capacity.max_frames);
  g.name_offset_in_slot = AlignUp(sizeof(SlotHead), 8);
  g.samples_offset_in_slot = AlignUp(g.name_offset_in_slot + capacity.max_name_bytes, 8);
  g.slot_bytes = AlignUp(g.samples_offset_in_slot + std::size_t{capacity.history} * sizeof(SampleSlot), kSegmentAlign);
  g.names_offset = AlignUp(sizeof(SegmentHeader), kSegmentAlign);
  g.slots_offset = AlignUp(g.names_offset + std::size_t{g.names_capacity} * sizeof(std::atomic<std::uint32_t>),
                           kSegmentAlign);
  g.total_bytes = g.slots_offset + std::size_t{capacity.max_frames} * g.slot_bytes;
  return g;
}

void StoreAuthority(SlotHead& slot, std::string_view authority) {
  const std::size_t n = std::min(authority.size(), kMaxAuthorityBytes);
  for (std::size_t w = 0; w < kMaxAuthorityBytes / 8; ++w) {
    std::uint64_t word = 0;
    for (std::size_t b = 0; b < 8 && w * 8 + b < n; ++b) {
      word |= std::uint64_t{static_cast<unsigned char>(authority[w * 8 + b])} << (8 * b);
    }
    slot.authority[w].store(word, std::memory_order_relaxed);
  }
  slot.authority_len.store(static_cast<std::uint32_t>(n), std::memory_order_relaxed);
}

}  // namespace internal

Result<std::size_t> SegmentBytes(const SegmentCapacity& capacity) {
  if (capacity.max_frames == 0 || capacity.max_frames > (1U << 22)) {
    return InvalidArgument("segment max_frames must be 1 to 4194304, got " + std::to_string(capacity.max_frames));
  }
  if (capacity.history < 2 || capacity.history > (1U << 20) || (capacity.history & (capacity.history - 1)) != 0) {
    return InvalidArgument("segment history must be a power of two from 2 to 1048576, got " +
                           std::to_string(capacity.history));
  }
  if (capacity.max_name_bytes == 0 || capacity.max_name_bytes > (1U << 16)) {
    return InvalidArgument("segment max_name_bytes must be 1 to 65536, got " + std::to_string(capacity.max_name_bytes));
  }
  const SegmentGeometry g = internal::GeometryFor(capacity);
  if (g.total_bytes > kMaxSegmentBytes) {
    return InvalidArgument("a segment of " + std::to_string(capacity.max_frames) + " frames × " +
                           std::to_string(capacity.history) + " samples needs " + std::to_string(g.total_bytes >> 20) +
                           " MiB, above the 16 GiB limit");
  }
  return g.total_bytes;
}

// ============================================================================ writer

namespace {

/// The writer's typed access to its own segment.
struct WriterAccess {
  std::byte* base;
  SegmentGeometry g;

  SegmentHeader& header() const { return *reinterpret_cast<SegmentHeader*>(base); }
  std::atomic<std::uint32_t>& name_entry(std::uint32_t i) const {
    return reinterpret_cast<std::atomic<std::uint32_t>*>(base + g.names_offset)[i];
  }
  SlotHead& slot(FrameId id) const {
    return *reinterpret_cast<SlotHead*>(base + g.slots_offset + static_cast<std::size_t>(id - 1) * g.slot_bytes);
  }
  char* name(FrameId id) const { return reinterpret_cast<char*>(&slot(id)) + g.name_offset_in_slot; }
  SampleSlot& sample(FrameId id, std::uint32_t head, std::uint32_t i) const {
    auto* ring = reinterpret_cast<SampleSlot*>(reinterpret_cast<std::byte*>(&slot(id)) + g.samples_offset_in_slot);
    return ring[(head + i) & (g.history - 1)];
  }
  std::string_view slot_name(FrameId id) const {
    return {name(id), slot(id).name_len.load(std::memory_order_relaxed)};
  }
  /// The name-table position of `name`: its entry, or the empty one where it would go.
  std::uint32_t Probe(std::string_view name) const {
    const std::uint32_t mask = g.names_capacity - 1;
    for (std::uint64_t i = internal::HashName(name) & mask;; i = (i + 1) & mask) {
      const std::uint32_t id = name_entry(static_cast<std::uint32_t>(i)).load(std::memory_order_relaxed);
      if (id == 0 || slot_name(id) == name) return static_cast<std::uint32_t>(i);
    }
  }
  void BeginWrite(SlotHead& s) const {
    s.seq.store(s.seq.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    internal::ReleaseFence();
  }
  void EndWrite(SlotHead& s) const {
    s.seq.store(s.seq.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }
  void UpdateSegment(FrameId id, std::uint32_t head, std::uint32_t i, std::uint32_t count) const {
    if (i + 1 >= count) return;
    Sample s0;
    Sample s1;
    sample(id, head, i).Load(s0);
    sample(id, head, i + 1).Load(s1);
    sample(id, head, i).v[internal::kSegmentValue].store(internal::MakeSlerpSegment(s0.q(), s1.q()).Packed(),
                                                         std::memory_order_relaxed);
  }
};

}  // namespace

SegmentWriter::SegmentWriter(void* memory, std::size_t bytes, const SegmentCapacity& capacity,
                             std::uint64_t generation, Duration cache_time)
    : base_(static_cast<std::byte*>(memory)),
      capacity_(capacity),
      generation_(generation),
      cache_ns_(cache_time.count()) {
  Result<std::size_t> need = SegmentBytes(capacity);
  if (!need) throw std::invalid_argument(need.error().message);
  if (bytes < *need) {
    throw std::invalid_argument("segment memory of " + std::to_string(bytes) + " bytes, " + std::to_string(*need) +
                                " needed");
  }
  const SegmentGeometry g = internal::GeometryFor(capacity);
  // The memory is zero-filled: every atomic's bytes already hold 0, its value.
  auto* h = new (base_) SegmentHeader{};
  h->layout_version = kSegmentLayoutVersion;
  h->header_bytes = sizeof(SegmentHeader);
  h->generation = generation;
  h->total_bytes = g.total_bytes;
  h->max_frames = g.max_frames;
  h->history = g.history;
  h->max_name_bytes = g.max_name_bytes;
  h->slot_bytes = static_cast<std::uint32_t>(g.slot_bytes);
  h->names_offset = g.names_offset;
  h->names_capacity = g.names_capacity;
  h->slots_offset = g.slots_offset;
  h->cache_ns = cache_ns_;
  h->complete.store(1, std::memory_order_relaxed);
  new (base_ + g.names_offset) std::atomic<std::uint32_t>[g.names_capacity]();
  // The slots are not constructed here: their zero bytes already are their initial values (the
  // atomics are lock-free and hold their values in their bytes), and writing them would touch
  // every page of a segment that is mostly spare capacity. A slot's pages are touched when a
  // frame first takes it.
  // kInitialising until the owner calls Serve(): a replica still catching up must not be read.
  h->state.store(static_cast<std::uint32_t>(SegmentState::kInitialising), std::memory_order_relaxed);
  h->magic.store(kSegmentMagic, std::memory_order_release);
}

void SegmentWriter::Serve() {
  reinterpret_cast<SegmentHeader*>(base_)->state.store(static_cast<std::uint32_t>(SegmentState::kLive),
                                                       std::memory_order_release);
}

void SegmentWriter::Beat(std::int64_t monotonic_ns) {
  reinterpret_cast<SegmentHeader*>(base_)->heartbeat_ns.store(monotonic_ns, std::memory_order_release);
}

void SegmentWriter::Close() {
  reinterpret_cast<SegmentHeader*>(base_)->state.store(static_cast<std::uint32_t>(SegmentState::kClosed),
                                                       std::memory_order_release);
}

namespace {

/// The slot of `name`, created (kind kNone) if it has none or only a removed one; 0 if the
/// segment has no slot left.
FrameId EnsureSlot(const WriterAccess& w, std::string_view name) {
  SegmentHeader& h = w.header();
  const std::uint32_t pos = w.Probe(name);
  const std::uint32_t existing = w.name_entry(pos).load(std::memory_order_relaxed);
  if (existing != 0 && w.slot(existing).kind.load(std::memory_order_relaxed) != internal::kSlotRemoved) {
    return existing;
  }
  const std::uint32_t used = h.frames_used.load(std::memory_order_relaxed);
  if (used >= w.g.max_frames || name.size() > w.g.max_name_bytes) return kNoFrame;
  const FrameId id = used + 1;
  std::memcpy(w.name(id), name.data(), name.size());
  w.slot(id).name_len.store(static_cast<std::uint32_t>(name.size()), std::memory_order_relaxed);
  h.frames_used.store(id, std::memory_order_release);
  // A frame seen again after its removal gets a new slot, as it gets a new id in the graph: the
  // samples of its children still name the old one and so end there, as in the graph.
  w.name_entry(pos).store(id, std::memory_order_release);
  return id;
}

/// Replaces the ring of `id` with one sample as a `kind` cache (a new frame or a static/dynamic
/// switch, which replaces the history as ROS 2 does).
void ReplaceWithSingle(const WriterAccess& w, FrameId id, const Sample& s, CacheKind kind,
                       std::string_view authority) {
  SlotHead& slot = w.slot(id);
  if (slot.truncated.load(std::memory_order_relaxed) != 0) {
    w.header().truncated_frames.fetch_sub(1, std::memory_order_relaxed);
  }
  w.BeginWrite(slot);
  slot.kind.store(static_cast<std::uint32_t>(kind), std::memory_order_relaxed);
  slot.head.store(0, std::memory_order_relaxed);
  w.sample(id, 0, 0).Store(s);
  slot.count.store(1, std::memory_order_relaxed);
  slot.truncated.store(0, std::memory_order_relaxed);
  internal::StoreAuthority(slot, authority);
  w.EndWrite(slot);
}

/// The prune FrameGraph's InsertDynamic_w does before an insert (tf2 ROS 2: stamps older than
/// newest − cache_time go), inside an open write. Returns how many went.
std::uint32_t Prune(const WriterAccess& w, FrameId id, std::int64_t cache_ns, std::uint32_t* head,
                    std::uint32_t* count) {
  if (*count == 0) return 0;
  const std::int64_t newest = w.sample(id, *head, *count - 1).stamp_ns.load(std::memory_order_relaxed);
  std::uint32_t drop = 0;
  while (drop < *count && w.sample(id, *head, drop).stamp_ns.load(std::memory_order_relaxed) + cache_ns < newest) {
    ++drop;
  }
  *head = (*head + drop) & (w.g.history - 1);
  *count -= drop;
  return drop;
}

void MarkTruncated(const WriterAccess& w, SlotHead& slot, bool truncated) {
  const bool was = slot.truncated.load(std::memory_order_relaxed) != 0;
  if (was == truncated) return;
  slot.truncated.store(truncated ? 1 : 0, std::memory_order_relaxed);
  if (truncated) {
    w.header().truncated_frames.fetch_add(1, std::memory_order_relaxed);
  } else {
    w.header().truncated_frames.fetch_sub(1, std::memory_order_relaxed);
  }
}

}  // namespace

void SegmentWriter::OnSet(std::string_view parent, std::string_view child, std::int64_t stamp_ns, const double* p,
                          const double* q_wxyz, bool is_static, std::string_view authority) {
  const WriterAccess w{base_, internal::GeometryFor(capacity_)};
  // Child first, then parent: the graph's id order, which the loop error's frame list shows.
  const FrameId cid = EnsureSlot(w, child);
  const FrameId pid = cid == kNoFrame ? kNoFrame : EnsureSlot(w, parent);
  if (cid == kNoFrame || pid == kNoFrame) {
    // Readers send everything to the service from now on: it has the frame, this segment not.
    w.header().complete.store(0, std::memory_order_release);
    frames_refused_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  Sample s;
  s.stamp_ns = stamp_ns;
  s.parent = pid;
  for (int i = 0; i < 3; ++i) s.v[i] = p[i];
  for (int i = 0; i < 4; ++i) s.v[3 + i] = q_wxyz[i];
  SlotHead& slot = w.slot(cid);
  const auto kind = static_cast<CacheKind>(slot.kind.load(std::memory_order_relaxed));
  if (is_static) {
    if (kind != CacheKind::kStatic) {
      ReplaceWithSingle(w, cid, s, CacheKind::kStatic, authority);
      return;
    }
    w.BeginWrite(slot);
    w.sample(cid, slot.head.load(std::memory_order_relaxed), 0).Store(s);
    internal::StoreAuthority(slot, authority);
    w.EndWrite(slot);
    return;
  }
  if (kind != CacheKind::kDynamic) {
    ReplaceWithSingle(w, cid, s, CacheKind::kDynamic, authority);
    return;
  }
  std::uint32_t head = slot.head.load(std::memory_order_relaxed);
  std::uint32_t count = std::min(slot.count.load(std::memory_order_relaxed), w.g.history);
  w.BeginWrite(slot);
  if (Prune(w, cid, cache_ns_, &head, &count) > 0) {
    // Everything older than the pruned samples is gone from the graph too: the ring is whole again.
    MarkTruncated(w, slot, false);
  }
  std::uint32_t j = count;  // first index with stamp >= s.stamp_ns
  while (j > 0 && w.sample(cid, head, j - 1).stamp_ns.load(std::memory_order_relaxed) >= stamp_ns) --j;
  const bool exact = j < count && w.sample(cid, head, j).stamp_ns.load(std::memory_order_relaxed) == stamp_ns;
  bool inserted = true;
  if (exact) {
    w.sample(cid, head, j).Store(s);
  } else {
    if (count == w.g.history) {
      // Full: the oldest goes (or the new sample, if it is older than all), and the ring is marked
      // truncated: the graph still has that sample, so lookups before the ring's oldest go to DDS.
      history_truncations_.fetch_add(1, std::memory_order_relaxed);
      MarkTruncated(w, slot, true);
      if (j == 0) {
        inserted = false;
      } else {
        head = (head + 1) & (w.g.history - 1);
        --count;
        --j;
      }
    }
    if (inserted) {
      Sample tmp;
      for (std::uint32_t k = count; k > j; --k) {
        w.sample(cid, head, k - 1).Load(tmp);
        w.sample(cid, head, k).Store(tmp);
      }
      w.sample(cid, head, j).Store(s);
      ++count;
    }
  }
  slot.head.store(head, std::memory_order_relaxed);
  slot.count.store(count, std::memory_order_relaxed);
  if (inserted) {
    if (j > 0) w.UpdateSegment(cid, head, j - 1, count);
    w.UpdateSegment(cid, head, j, count);
  }
  internal::StoreAuthority(slot, authority);
  w.EndWrite(slot);
}

void SegmentWriter::OnClear() {
  const WriterAccess w{base_, internal::GeometryFor(capacity_)};
  const std::uint32_t used = w.header().frames_used.load(std::memory_order_relaxed);
  for (FrameId id = 1; id <= used; ++id) {
    SlotHead& slot = w.slot(id);
    if (slot.kind.load(std::memory_order_relaxed) != static_cast<std::uint32_t>(CacheKind::kDynamic)) continue;
    w.BeginWrite(slot);
    slot.count.store(0, std::memory_order_relaxed);
    slot.head.store(0, std::memory_order_relaxed);
    MarkTruncated(w, slot, false);
    w.EndWrite(slot);
  }
}

void SegmentWriter::OnRemove(std::string_view name) {
  const WriterAccess w{base_, internal::GeometryFor(capacity_)};
  const std::uint32_t id = w.name_entry(w.Probe(name)).load(std::memory_order_relaxed);
  if (id == 0) return;
  SlotHead& slot = w.slot(id);
  w.BeginWrite(slot);
  slot.kind.store(internal::kSlotRemoved, std::memory_order_relaxed);
  slot.count.store(0, std::memory_order_relaxed);
  MarkTruncated(w, slot, false);
  w.EndWrite(slot);
}

void SegmentWriter::OnPrune(std::string_view name) {
  const WriterAccess w{base_, internal::GeometryFor(capacity_)};
  const std::uint32_t id = w.name_entry(w.Probe(name)).load(std::memory_order_relaxed);
  if (id == 0) return;
  SlotHead& slot = w.slot(id);
  if (slot.kind.load(std::memory_order_relaxed) != static_cast<std::uint32_t>(CacheKind::kDynamic)) return;
  std::uint32_t head = slot.head.load(std::memory_order_relaxed);
  std::uint32_t count = std::min(slot.count.load(std::memory_order_relaxed), w.g.history);
  w.BeginWrite(slot);
  if (Prune(w, id, cache_ns_, &head, &count) > 0) MarkTruncated(w, slot, false);
  slot.head.store(head, std::memory_order_relaxed);
  slot.count.store(count, std::memory_order_relaxed);
  w.EndWrite(slot);
}

// ============================================================================ reader

namespace internal {

namespace {

CacheKind ReadableKind(std::uint32_t stored) {
  return stored == static_cast<std::uint32_t>(CacheKind::kDynamic)  ? CacheKind::kDynamic
         : stored == static_cast<std::uint32_t>(CacheKind::kStatic) ? CacheKind::kStatic
                                                                    : CacheKind::kNone;
}

}  // namespace

std::string_view SegmentTable::Frame::name() const {
  const std::uint32_t n = std::min(slot_->name_len.load(std::memory_order_relaxed), table_->g_.max_name_bytes);
  return {reinterpret_cast<const char*>(slot_) + table_->g_.name_offset_in_slot, n};
}

bool SegmentTable::Frame::has_cache() const {
  return ReadableKind(slot_->kind.load(std::memory_order_relaxed)) != CacheKind::kNone;
}

SegmentRing SegmentTable::Frame::Ring() const {
  return SegmentRing{slot_->count, slot_->head,
                     reinterpret_cast<const SampleSlot*>(reinterpret_cast<const std::byte*>(slot_) +
                                                         table_->g_.samples_offset_in_slot),
                     table_->g_.history - 1};
}

template <typename Attempt>
bool SegmentTable::Frame::Consistent(Attempt&& attempt) const {
  const SegmentRing ring = Ring();
  for (int tries = 0; tries < SegmentView::kMaxTornRetries; ++tries) {
    const std::uint64_t s1 = slot_->seq.load(std::memory_order_acquire);
    if (s1 & 1U) {
      CpuRelax();
      continue;
    }
    attempt(ReadableKind(slot_->kind.load(std::memory_order_relaxed)), ring);
    AcquireFence();
    if (slot_->seq.load(std::memory_order_relaxed) == s1) return true;
  }
  // Torn for every try: a writer stopped mid-write (killed), or one far slower than a reader.
  table_->ctx_->unreliable = true;
  return false;
}

void SegmentTable::Frame::CheckPose(Pose& X) const {
  double n2 = 0;
  bool finite = true;
  for (int i = 0; i < 4; ++i) {
    n2 += X.q[i] * X.q[i];
    finite = finite && std::isfinite(X.q[i]);
  }
  for (int i = 0; i < 3; ++i) finite = finite && std::isfinite(X.p[i]);
  if (!finite || std::abs(n2 - 1) > 1e-9) {
    table_->ctx_->unreliable = true;
    X = Pose{};  // the walk goes on composing unit quaternions, as its invariants expect
  }
}

template <bool kWithPose>
LinkRead SegmentTable::Frame::ReadAt(std::int64_t t_ns) const {
  Uninitialized<LinkAttempt> storage;
  LinkAttempt& at = storage.get();
  bool truncated = false;
  if (!Consistent([&](CacheKind kind, const SegmentRing& ring) {
        AttemptReadAt<kWithPose>(kind, &ring, t_ns, at);
        truncated = slot_->truncated.load(std::memory_order_relaxed) != 0;
      })) {
    return LinkRead{};  // kNoCache: the chain ends; the call is unreliable anyway
  }
  if constexpr (kWithPose) {
    if (at.n == 2) {
      Pose a{{at.a.v[3], at.a.v[4], at.a.v[5], at.a.v[6]}, {at.a.v[0], at.a.v[1], at.a.v[2]}};
      Pose b{{at.b.v[3], at.b.v[4], at.b.v[5], at.b.v[6]}, {at.b.v[0], at.b.v[1], at.b.v[2]}};
      CheckPose(a);
      CheckPose(b);
    }
  }
  LinkRead r = FinishLinkRead(at, t_ns);
  if constexpr (kWithPose) {
    if (r.status == LinkRead::Status::kOk) CheckPose(r.X_PC);
  }
  // Before the oldest sample of a ring that dropped samples for capacity: the graph may still
  // have data there.
  if (truncated && r.status == LinkRead::Status::kPast) table_->ctx_->unreliable = true;
  return r;
}

template LinkRead SegmentTable::Frame::ReadAt<true>(std::int64_t t_ns) const;
template LinkRead SegmentTable::Frame::ReadAt<false>(std::int64_t t_ns) const;

LatestMeta SegmentTable::Frame::ReadLatest() const {
  LatestMeta m;
  if (!Consistent([&](CacheKind kind, const SegmentRing& ring) { AttemptReadLatest(kind, &ring, m); })) {
    return LatestMeta{};
  }
  return m;
}

void SegmentTable::Frame::ReadNewest(NewestRead* out) const {
  if (!Consistent([&](CacheKind kind, const SegmentRing& ring) { AttemptReadNewest(kind, &ring, out); })) {
    out->parent = kNoFrame;
    return;
  }
  if (out->parent != kNoFrame) CheckPose(out->X_PC);
}

bool SegmentTable::Frame::Info(FrameInfo* out) const {
  CacheKind kind = CacheKind::kNone;
  std::uint32_t count = 0;
  Sample newest;
  Sample oldest;
  bool truncated = false;
  std::uint32_t authority_len = 0;
  std::uint64_t authority[kMaxAuthorityBytes / 8] = {};
  const bool ok = Consistent([&](CacheKind k, const SegmentRing& ring) {
    kind = k;
    count = std::min(ring.count.load(std::memory_order_relaxed), ring.capacity());
    const std::uint32_t head = ring.head.load(std::memory_order_relaxed);
    if (kind == CacheKind::kNone || count == 0) return;
    ring.at(head, count - 1).Load(newest);
    ring.at(head, 0).Load(oldest);
    truncated = slot_->truncated.load(std::memory_order_relaxed) != 0;
    authority_len = std::min<std::uint32_t>(slot_->authority_len.load(std::memory_order_relaxed), kMaxAuthorityBytes);
    for (std::size_t w = 0; w < kMaxAuthorityBytes / 8; ++w) authority[w] = slot_->authority[w].load(std::memory_order_relaxed);
  });
  if (!ok || kind == CacheKind::kNone || count == 0) return false;
  if (truncated) table_->ctx_->unreliable = true;  // its sample_count is not the graph's
  out->name = std::string(name());
  const Ptr p = table_->Get(newest.parent);
  out->parent = p == nullptr ? std::string() : std::string(p->name());
  out->is_static = kind == CacheKind::kStatic;
  out->latest_stamp = FromNanoseconds(newest.stamp_ns);
  out->oldest_stamp = FromNanoseconds(oldest.stamp_ns);
  out->sample_count = count;
  out->authority.resize(authority_len);
  for (std::uint32_t i = 0; i < authority_len; ++i) {
    out->authority[i] = static_cast<char>((authority[i / 8] >> (8 * (i % 8))) & 0xFF);
  }
  return true;
}

SegmentTable::Ptr SegmentTable::Get(FrameId id) const {
  if (id == kNoFrame || id > end_id() - 1) return nullptr;
  const SlotHead* slot = Slot(id);
  if (slot->kind.load(std::memory_order_relaxed) == kSlotRemoved) return nullptr;
  return Ptr(Frame(this, slot, id));
}

SegmentTable::Ptr SegmentTable::Find(std::string_view name) const {
  const auto* entries = reinterpret_cast<const std::atomic<std::uint32_t>*>(base_ + g_.names_offset);
  const std::uint32_t mask = g_.names_capacity - 1;
  FrameId end = end_id();
  std::uint64_t i = HashName(name) & mask;
  for (std::uint32_t probes = 0; probes < g_.names_capacity; ++probes, i = (i + 1) & mask) {
    const std::uint32_t id = entries[i].load(std::memory_order_acquire);
    if (id == 0) return nullptr;
    if (id >= end) end = end_id();  // a frame created since this call loaded the count
    if (id >= end) {
      // The writer publishes a slot before its entry: corrupt.
      ctx_->unreliable = true;
      return nullptr;
    }
    const Frame f(this, Slot(id), id);
    if (f.name() != name) continue;
    if (Slot(id)->kind.load(std::memory_order_relaxed) == kSlotRemoved) return nullptr;
    return Ptr(f);
  }
  return nullptr;
}

FrameId SegmentTable::end_id() const {
  return std::min(header().frames_used.load(std::memory_order_acquire), g_.max_frames) + 1;
}

Result<StampedTransform> SegmentGraph::Lookup(std::string_view target, std::string_view source, QueryTime time) const {
  return GraphWalker<SegmentTable>(table_).Lookup(target, source, time);
}

Result<StampedTransform> SegmentGraph::Lookup(std::string_view target, QueryTime target_time, std::string_view source,
                                              QueryTime source_time, std::string_view fixed) const {
  return GraphWalker<SegmentTable>(table_).LookupTimeTravel(target, target_time, source, source_time, fixed);
}

Status SegmentGraph::CanTransform(std::string_view target, std::string_view source, QueryTime time) const {
  return GraphWalker<SegmentTable>(table_).CanTransform(target, source, time);
}

Status SegmentGraph::CanTransform(std::string_view target, QueryTime target_time, std::string_view source,
                                  QueryTime source_time, std::string_view fixed) const {
  return GraphWalker<SegmentTable>(table_).CanTransform(target, target_time, source, source_time, fixed);
}

std::vector<FrameInfo> SegmentGraph::Frames() const {
  std::vector<FrameInfo> out;
  const FrameId end = table_.end_id();
  for (FrameId id = 1; id < end; ++id) {
    const SegmentTable::Ptr f = table_.Get(id);
    if (f == nullptr) continue;
    FrameInfo info;
    if (f->Info(&info)) out.push_back(std::move(info));
  }
  std::sort(out.begin(), out.end(), [](const FrameInfo& a, const FrameInfo& b) { return a.name < b.name; });
  return out;
}

}  // namespace internal

Result<SegmentView> SegmentView::Open(const void* memory, std::size_t bytes) {
  const auto* base = static_cast<const std::byte*>(memory);
  if (memory == nullptr || bytes < sizeof(SegmentHeader)) {
    return InvalidArgument("segment of " + std::to_string(bytes) + " bytes is smaller than its header");
  }
  const auto& h = *reinterpret_cast<const SegmentHeader*>(base);
  if (h.magic.load(std::memory_order_acquire) != kSegmentMagic) {
    return InvalidArgument("not a framegraph segment (bad magic), or its writer has not finished laying it out");
  }
  if (h.layout_version != kSegmentLayoutVersion) {
    return InvalidArgument("segment layout version " + std::to_string(h.layout_version) + ", this reader knows " +
                           std::to_string(kSegmentLayoutVersion));
  }
  const SegmentCapacity capacity{h.max_frames, h.history, h.max_name_bytes};
  Result<std::size_t> need = SegmentBytes(capacity);
  if (!need) return InvalidArgument("segment header: " + need.error().message);
  const SegmentGeometry g = internal::GeometryFor(capacity);
  if (h.header_bytes != sizeof(SegmentHeader) || h.total_bytes != g.total_bytes || h.slot_bytes != g.slot_bytes ||
      h.names_offset != g.names_offset || h.names_capacity != g.names_capacity || h.slots_offset != g.slots_offset) {
    return InvalidArgument("segment header: its geometry does not match its capacity");
  }
  if (g.total_bytes > bytes) {
    return InvalidArgument("segment declares " + std::to_string(g.total_bytes) + " bytes, the mapping has " +
                           std::to_string(bytes));
  }
  SegmentView v;
  v.base_ = base;
  v.bytes_ = bytes;
  v.capacity_ = capacity;
  v.generation_ = h.generation;
  return v;
}

std::int64_t SegmentView::heartbeat_ns() const {
  return reinterpret_cast<const SegmentHeader*>(base_)->heartbeat_ns.load(std::memory_order_acquire);
}

SegmentState SegmentView::state() const {
  const std::uint32_t s = reinterpret_cast<const SegmentHeader*>(base_)->state.load(std::memory_order_acquire);
  return s == static_cast<std::uint32_t>(SegmentState::kLive)     ? SegmentState::kLive
         : s == static_cast<std::uint32_t>(SegmentState::kClosed) ? SegmentState::kClosed
                                                                  : SegmentState::kInitialising;
}

bool SegmentView::complete() const {
  return reinterpret_cast<const SegmentHeader*>(base_)->complete.load(std::memory_order_acquire) != 0;
}

std::optional<Reply> SegmentView::Execute(const Request& request) const {
  if (!IsReadOnly(request) || !complete()) return std::nullopt;
  const internal::SegmentGeometry g = internal::GeometryFor(capacity_);
  internal::SegmentReadContext ctx;
  const internal::SegmentTable table(base_, g, &ctx);
  Reply reply = internal::ExecuteRead(internal::SegmentGraph(table), request);
  if (ctx.unreliable) return std::nullopt;
  return reply;
}

std::optional<Result<StampedTransform>> SegmentView::Lookup(std::string_view target, std::string_view source,
                                                            QueryTime time) const {
  if (!complete()) return std::nullopt;
  const internal::SegmentGeometry g = internal::GeometryFor(capacity_);
  internal::SegmentReadContext ctx;
  const internal::SegmentTable table(base_, g, &ctx);
  Result<StampedTransform> X_TS = internal::SegmentGraph(table).Lookup(target, source, time);
  if (ctx.unreliable) return std::nullopt;
  return X_TS;
}

}  // namespace framegraph::core
