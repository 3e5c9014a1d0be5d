#pragma once

// The frame graph as a flat, offset-based block of memory that one writer (framegraphd) keeps up
// to date and any number of readers, in other processes, answer lookups from without writing a
// byte (docs/shared-memory.md). Core knows only the layout and the protocol over a span of bytes;
// creating and mapping the POSIX shared-memory object is transport's (transport/shm.h).
//
// Writer: a SegmentWriter lays the segment out, and a FrameGraph given it in
// FrameGraphOptions::segment mirrors every accepted change into it, under the graph's writer lock,
// so the segment holds the same frames, the same samples in the same rings, as the graph (up to
// the segment's capacity, see SegmentCapacity).
//
// Reader: SegmentView checks a mapping's header and geometry once, then answers read-only core
// requests (lookup, time travel, can_transform, transform_point/pose, frames, the algebra) through
// the same tree walk and the same Execute() code as the graph, so its replies are the service's,
// error texts included. Each ring is read under its own sequence counter (a seqlock), retried a
// bounded number of times; every offset, index and length is bounded against the mapping, so no
// byte pattern can make a reader crash or loop. What it cannot answer exactly (a ring that stayed
// torn, a time older than a ring truncated for capacity, a segment marked incomplete) it refuses
// with nullopt, and the caller asks the service over DDS instead.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/frame_name.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/core/time.h"

namespace framegraph::core {

/// "FGRAPHSM" little-endian, and the layout version this build reads and writes.
inline constexpr std::uint64_t kSegmentMagic = 0x4D5348504152'4746ULL;
inline constexpr std::uint32_t kSegmentLayoutVersion = 1;

/// How much a segment holds.
///  - max_frames: frames created over the segment's life (a frame removed by expiry and seen again
///    takes a new slot, as it takes a new id in the graph). When none is left the writer refuses
///    the frame (counted, SegmentWriter::frames_refused) and marks the segment incomplete: readers
///    then send everything to the service, which has the frame.
///  - history: samples per frame ring, a power of two. A frame that gets more samples within the
///    graph's cache_time drops its oldest (counted, history_truncations); lookups older than what
///    such a ring holds are refused to DDS, everything newer is answered exactly.
///  - max_name_bytes: the longest frame name (as FrameGraphOptions::max_frame_name_bytes).
struct SegmentCapacity {
  std::uint32_t max_frames = 1024;
  std::uint32_t history = 1024;
  std::uint32_t max_name_bytes = kDefaultMaxFrameNameBytes;
};

/// The bytes a segment of `capacity` needs, or kInvalidArgument naming the bad field (history not
/// a power of two, zero sizes, a total above 16 GiB).
Result<std::size_t> SegmentBytes(const SegmentCapacity& capacity);

/// The state a segment's header declares.
enum class SegmentState : std::uint32_t { kInitialising = 0, kLive = 1, kClosed = 2 };

/// The single writer of a segment. Not thread-safe: its FrameGraph calls the On* hooks under its
/// writer lock; Beat and Close may come from another thread (they touch only header atomics).
class SegmentWriter {
 public:
  /// Lays out a segment of `capacity` over [memory, memory + bytes) (bytes >= SegmentBytes; the
  /// memory zero-filled, as a fresh ftruncate'd object is) and marks it live. `generation`
  /// identifies this writer's segment (a restarted server picks a new one); `cache_time` is the
  /// graph's. Throws std::invalid_argument if the capacity is bad or the memory too small.
  SegmentWriter(void* memory, std::size_t bytes, const SegmentCapacity& capacity, std::uint64_t generation,
                Duration cache_time);
  SegmentWriter(const SegmentWriter&) = delete;
  SegmentWriter& operator=(const SegmentWriter&) = delete;

  /// The writer is alive at `monotonic_ns` (CLOCK_MONOTONIC): readers call a segment stale when
  /// its heartbeat is older than their limit.
  void Beat(std::int64_t monotonic_ns);
  /// Readers may answer from the segment (state kLive). A new segment is kInitialising, which
  /// readers do not answer from, until this: the server calls it once it serves (a replica that is
  /// still catching up with its peers would give answers its peers would not).
  void Serve();
  /// The writer has stopped: readers leave this segment at their next call.
  void Close();

  // ---- Mirror hooks: called by FrameGraph under its writer lock, after the graph accepted ----
  /// A sample of `child` in `parent` (p xyz, q wxyz) was accepted; authority as Set's.
  void OnSet(std::string_view parent, std::string_view child, std::int64_t stamp_ns, const double* p,
             const double* q_wxyz, bool is_static, std::string_view authority);
  /// Every dynamic history was emptied (FrameGraph::Clear).
  void OnClear();
  /// `name` was removed from the graph (RemoveStaleFrames).
  void OnRemove(std::string_view name);
  /// A sample of dynamic `child` was refused as old data after the graph pruned its ring (tf2's
  /// prune-then-reject): the same prune here.
  void OnPrune(std::string_view child);

  /// Frames the segment had no slot for. Counted under the writer lock; readable from any thread
  /// (the server's heartbeat and /metrics read them without that lock).
  std::uint64_t frames_refused() const { return frames_refused_.load(std::memory_order_relaxed); }
  /// Samples dropped from full rings.
  std::uint64_t history_truncations() const { return history_truncations_.load(std::memory_order_relaxed); }
  std::uint64_t generation() const { return generation_; }

 private:
  std::byte* base_;
  SegmentCapacity capacity_;
  std::uint64_t generation_;
  std::int64_t cache_ns_;
  std::atomic<std::uint64_t> frames_refused_{0};
  std::atomic<std::uint64_t> history_truncations_{0};
};

/// A reader's view of a mapped segment. Cheap to copy; the memory must outlive it.
class SegmentView {
 public:
  /// Checks magic, layout version and that every region the header declares lies inside
  /// [memory, memory + bytes). The error (kInvalidArgument) says what does not match.
  static Result<SegmentView> Open(const void* memory, std::size_t bytes);

  std::uint64_t generation() const { return generation_; }
  /// The header's live fields (each one atomic load).
  std::int64_t heartbeat_ns() const;
  SegmentState state() const;
  /// False once the writer refused a frame for lack of slots.
  bool complete() const;

  /// Answers a read-only core request as core::Execute against the writer's graph would, or
  /// nullopt when this segment cannot answer it exactly (a set, a ring torn for longer than the
  /// retry bound, a time older than a truncated ring holds, frames with a truncated ring, an
  /// incomplete segment, corrupt data found on the way). Never throws, never loops unbounded.
  std::optional<Reply> Execute(const Request& request) const;

  /// The direct read path: X_target_source at `time` (an exact time, or the latest common time),
  /// exactly what FrameGraph::Lookup / LookupLatest on the writer's graph return (the same walk,
  /// error codes and texts), without building a Request or a Reply. nullopt when this segment
  /// cannot answer exactly, as for Execute. Never throws, never loops unbounded.
  /// (Execute's lookup adds the query-time checks and the overflow check of requests.h's
  /// CheckLookupQuery and LookupReplyFrom around this.)
  std::optional<Result<StampedTransform>> Lookup(std::string_view target, std::string_view source,
                                                 QueryTime time) const;
  std::optional<Result<StampedTransform>> Lookup(std::string_view target, std::string_view source,
                                                 TimePoint time) const {
    return Lookup(target, source, QueryTime::At(time));
  }
  std::optional<Result<StampedTransform>> LookupLatest(std::string_view target, std::string_view source) const {
    return Lookup(target, source, QueryTime::Latest());
  }

  /// Reads a ring may retry before it gives up as torn.
  static constexpr int kMaxTornRetries = 256;

 private:
  SegmentView() = default;
  const std::byte* base_ = nullptr;
  std::size_t bytes_ = 0;
  SegmentCapacity capacity_;  ///< as validated by Open: the header is not read for it again
  std::uint64_t generation_ = 0;
};

/// Whether `request` is one a SegmentView can answer (reads and algebra; not set).
bool IsReadOnly(const Request& request);

}  // namespace framegraph::core
