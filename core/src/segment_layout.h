#pragma once

// The layout of a frame-graph segment (framegraph/core/segment.h) and the reader's storage over
// it, which GraphWalker (graph_walk.h) walks exactly as it walks the FrameGraph's own tables.
//
// Layout, all offsets from the segment's start, every region 64-byte aligned:
//   SegmentHeader                        at 0
//   name table: names_capacity × atomic<uint32> slot id (0 = empty), open addressing by HashName
//   slots: max_frames × slot_bytes, slot id k (1-based) at slots_offset + (k - 1) · slot_bytes:
//     SlotHead | name bytes (max_name_bytes, rounded up to 8) | history × SampleSlot
// Immutable once the header's magic is published: the geometry fields. Immutable once a slot is
// published (frames_used and its name-table entry, both release stores): its name. Under the
// slot's seqlock: kind, head, count, truncated, the authority and the samples.

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/frame_name.h"
#include "framegraph/core/segment.h"
#include "time_cache.h"

namespace framegraph::core::internal {

struct SegmentHeader {
  std::atomic<std::uint64_t> magic;  ///< kSegmentMagic, stored (release) last by the writer
  std::uint32_t layout_version;
  std::uint32_t header_bytes;
  std::uint64_t generation;
  std::uint64_t total_bytes;
  std::uint32_t max_frames;
  std::uint32_t history;
  std::uint32_t max_name_bytes;
  std::uint32_t slot_bytes;
  std::uint64_t names_offset;
  std::uint32_t names_capacity;  ///< a power of two, > 2 · max_frames
  std::uint32_t reserved0;
  std::uint64_t slots_offset;
  std::int64_t cache_ns;
  alignas(64) std::atomic<std::int64_t> heartbeat_ns;
  std::atomic<std::uint32_t> state;             ///< SegmentState
  std::atomic<std::uint32_t> frames_used;       ///< slots handed out: ids 1..frames_used
  std::atomic<std::uint32_t> complete;          ///< 0 once a frame was refused for lack of slots
  std::atomic<std::uint32_t> truncated_frames;  ///< frames whose ring holds less than the graph's
};

/// Slot kinds: CacheKind's values, and a tombstone for a removed frame.
inline constexpr std::uint32_t kSlotRemoved = 3;

struct SlotHead {
  std::atomic<std::uint64_t> seq;
  std::atomic<std::uint32_t> kind;       ///< CacheKind or kSlotRemoved
  std::atomic<std::uint32_t> head;
  std::atomic<std::uint32_t> count;
  std::atomic<std::uint32_t> truncated;  ///< 1: older samples were dropped for capacity
  std::atomic<std::uint32_t> name_len;   ///< immutable once published
  std::atomic<std::uint32_t> authority_len;
  std::atomic<std::uint64_t> authority[kMaxAuthorityBytes / 8];
};

inline constexpr std::size_t kSegmentAlign = 64;
inline constexpr std::size_t AlignUp(std::size_t n, std::size_t a) { return (n + a - 1) / a * a; }

/// Where everything is, from the header's geometry (validated by SegmentView::Open).
struct SegmentGeometry {
  std::uint32_t max_frames = 0;
  std::uint32_t history = 0;
  std::uint32_t max_name_bytes = 0;
  std::uint32_t names_capacity = 0;
  std::size_t slot_bytes = 0;
  std::size_t names_offset = 0;
  std::size_t slots_offset = 0;
  std::size_t name_offset_in_slot = 0;
  std::size_t samples_offset_in_slot = 0;
  std::size_t total_bytes = 0;
};

/// The geometry of a segment of `capacity` (SegmentBytes checked it).
SegmentGeometry GeometryFor(const SegmentCapacity& capacity);

/// The stored authority (up to kMaxAuthorityBytes) packed into words for relaxed atomic access.
void StoreAuthority(SlotHead& slot, std::string_view authority);

/// A slot's ring, as ring_read.h reads it.
struct SegmentRing {
  const std::atomic<std::uint32_t>& count;
  const std::atomic<std::uint32_t>& head;
  const SampleSlot* slots;
  std::uint32_t mask;
  std::uint32_t capacity() const { return mask + 1; }
  const SampleSlot& at(std::uint32_t first, std::uint32_t i) const { return slots[(first + i) & mask]; }
};

/// What one reader call learnt on its way: whether its answer may differ from the service's.
struct SegmentReadContext {
  bool unreliable = false;
};

/// The reader's storage over a validated segment, for one call.
class SegmentTable {
 public:
  SegmentTable(const std::byte* base, const SegmentGeometry& g, SegmentReadContext* ctx)
      : base_(base), g_(g), ctx_(ctx) {}

  class Frame {
   public:
    Frame() = default;
    Frame(const SegmentTable* table, const SlotHead* slot, FrameId id) : table_(table), slot_(slot), id_(id) {}
    FrameId id() const { return id_; }
    std::string_view name() const;
    bool has_cache() const;
    template <bool kWithPose = true>
    LinkRead ReadAt(std::int64_t t_ns) const;
    LatestMeta ReadLatest() const;
    void ReadNewest(NewestRead* out) const;
    /// The frame as FrameGraph::Frames() lists it; false if it has no sample (or gave up).
    bool Info(FrameInfo* out) const;

   private:
    SegmentRing Ring() const;
    /// One consistent read: `attempt(kind, ring)` between the seq loads, at most kMaxTornRetries
    /// times. False (and the call marked unreliable) if the ring stayed torn.
    template <typename Attempt>
    bool Consistent(Attempt&& attempt) const;
    /// A sample's pose must be finite and its quaternion unit: anything else is corrupt (the call
    /// is marked unreliable and X replaced by the identity).
    void CheckPose(Pose& X) const;

    const SegmentTable* table_ = nullptr;
    const SlotHead* slot_ = nullptr;
    FrameId id_ = kNoFrame;
  };

  /// Dereferences to a Frame; compares with nullptr (GraphWalker's FramePtr).
  class Ptr {
   public:
    Ptr() = default;
    Ptr(std::nullptr_t) {}  // NOLINT: implicit, as a pointer's
    explicit Ptr(const Frame& f) : frame_(f), valid_(true) {}
    const Frame& operator*() const { return frame_; }
    const Frame* operator->() const { return &frame_; }
    friend bool operator==(const Ptr& p, std::nullptr_t) { return !p.valid_; }

   private:
    Frame frame_;
    bool valid_ = false;
  };

  Ptr Get(FrameId id) const;
  Ptr Find(std::string_view name) const;
  FrameId end_id() const;
  SegmentReadContext& context() const { return *ctx_; }
  const SegmentGeometry& geometry() const { return g_; }
  const SegmentHeader& header() const { return *reinterpret_cast<const SegmentHeader*>(base_); }

 private:
  const SlotHead* Slot(FrameId id) const {
    return reinterpret_cast<const SlotHead*>(base_ + g_.slots_offset + static_cast<std::size_t>(id - 1) * g_.slot_bytes);
  }
  const std::byte* base_;
  SegmentGeometry g_;
  SegmentReadContext* ctx_;
};

/// A segment as core::Execute's graph: the read entry points FrameGraph has (requests.cc).
class SegmentGraph {
 public:
  explicit SegmentGraph(const SegmentTable& table) : table_(table) {}
  Result<StampedTransform> Lookup(std::string_view target, std::string_view source, QueryTime time) const;
  Result<StampedTransform> Lookup(std::string_view target, QueryTime target_time, std::string_view source,
                                  QueryTime source_time, std::string_view fixed) const;
  Status CanTransform(std::string_view target, std::string_view source, QueryTime time) const;
  Status CanTransform(std::string_view target, QueryTime target_time, std::string_view source, QueryTime source_time,
                      std::string_view fixed) const;
  std::vector<FrameInfo> Frames() const;

 private:
  const SegmentTable& table_;
};

/// core::Execute for the read-only requests, over any graph with FrameGraph's read entry points
/// (requests.cc instantiates it for FrameGraph and SegmentGraph). A set is refused.
template <typename Graph>
Reply ExecuteRead(const Graph& graph, const Request& request);

}  // namespace framegraph::core::internal
