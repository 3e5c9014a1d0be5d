#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "framegraph/core/frame_id.h"
#include "framegraph/core/frame_name.h"
#include "framegraph/core/result.h"
#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/time.h"

namespace framegraph::core {

/// X_target_source at `stamp`: maps points in the source frame into the target frame.
struct StampedTransform {
  TimePoint stamp{};
  RigidTransform X_target_source;
};

class SegmentWriter;

struct FrameGraphOptions {
  /// How much dynamic history each frame keeps, as tf2's cache_time. Static edges never expire.
  Duration cache_time = std::chrono::seconds(10);
  /// Longest frame name Set accepts (ValidateFrameName's max_bytes).
  std::size_t max_frame_name_bytes = kDefaultMaxFrameNameBytes;
  /// Most frames the graph holds at once: a Set that would create more is refused with
  /// kInvalidArgument naming the limit (a frame removed by expiry makes room again). The server
  /// sets it from its config (limits.max_frames); the default bounds nothing.
  std::size_t max_frames = std::numeric_limits<std::size_t>::max();
  /// The clock that stamps each sample's arrival (RemoveStaleFrames measures silence with it).
  /// Empty: std::chrono::steady_clock::now. Tests inject a fake one to be deterministic.
  std::function<SteadyTime()> arrival_clock = {};
  /// If set, every accepted change is mirrored into this shared-memory segment (segment.h), under
  /// the writer lock, so that readers in other processes see what the graph holds. Not owned: it
  /// must outlive the graph.
  SegmentWriter* segment = nullptr;
};

/// One frame as listed by FrameGraph::Frames().
struct FrameInfo {
  std::string name;
  std::string parent;       ///< parent of the newest sample; "" for a root
  bool is_static = false;
  TimePoint latest_stamp{};  ///< newest sample; for a static frame, the stamp it was set with
  TimePoint oldest_stamp{};
  std::size_t sample_count = 0;
  std::string authority;    ///< who set the newest sample (e.g. a DDS writer GUID); may be ""
};

/// Outcome delivered to a transformable-request callback.
enum class Transformability { kAvailable, kImpossible, kCancelled };

/// The frame graph: a forest of frames, each with a time-stamped history of its pose in its
/// parent, with tf2 BufferCore's lookup semantics (ROS 2 flavour; docs/tf2_semantics.md).
///
/// Times: Lookup and CanTransform take an exact TimePoint; the latest common time has its own
/// entry points (LookupLatest, CanTransformLatest) or QueryTime::Latest(). No TimePoint is a
/// sentinel here (time.h).
///
/// Thread safety: any number of concurrent readers (Lookup*, CanTransform*, Frames, FindFrame)
/// together with writers (Set, RemoveStaleFrames, Clear). Writers are serialised among
/// themselves by an internal writer lock; readers take no lock that other readers share and
/// never wait for a writer longer than one sample copy. No callback runs while a lock is held.
///
/// Storage: topology (ids, names) is separate from per-frame sample storage. Each frame keeps its
/// samples contiguous and sorted by time, searched by binary search.
///
/// Non-copyable, non-movable.
class FrameGraph {
 public:
  explicit FrameGraph(FrameGraphOptions options = {});
  ~FrameGraph();
  FrameGraph(const FrameGraph&) = delete;
  FrameGraph& operator=(const FrameGraph&) = delete;

  /// Inserts X_PC, child C's pose in parent P, at `stamp`, and records its arrival time (the
  /// options' arrival_clock) for RemoveStaleFrames.
  /// Errors (kInvalidArgument), each naming the frame and the problem:
  ///  - a name that breaks ValidateFrameName (with the options' max_frame_name_bytes);
  ///  - an authority longer than kMaxAuthorityBytes;
  ///  - parent == child;
  ///  - a non-finite number in X_PC;
  ///  - an edge that would close a loop (the message names the loop, e.g. "a -> b -> c -> a");
  ///  - a dynamic stamp older than (newest − cache_time) for that frame (tf2's TF_OLD_DATA).
  /// The same stamp twice: the newer value replaces the older. Switching a frame between static
  /// and dynamic replaces its history, as ROS 2 does.
  Status Set(std::string_view parent, std::string_view child, TimePoint stamp, const RigidTransform& X_PC,
             bool is_static, std::string_view authority = {});

  /// X_target_source at exactly `time`, interpolated between samples.
  /// Errors and texts are tf2's: kInvalidArgument (bad name), kLookup (unknown frame, loop),
  /// kConnectivity, kExtrapolation with its kind (past / future / no data).
  Result<StampedTransform> Lookup(std::string_view target, std::string_view source, TimePoint time) const;
  /// X_target_source at the latest common time of the chain (tf2's lookupTransform at
  /// TimePointZero): the minimum over the chain's dynamic links of their newest stamp, or 0 when
  /// every link is static. The result's stamp is that time. Errors as Lookup.
  Result<StampedTransform> LookupLatest(std::string_view target, std::string_view source) const;
  /// Either of the two above.
  Result<StampedTransform> Lookup(std::string_view target, std::string_view source, QueryTime time) const;

  /// Time travel: X_target(target_time)_source(source_time), through `fixed`, which is assumed
  /// not to move. The result's stamp is the resolved target time.
  Result<StampedTransform> Lookup(std::string_view target, QueryTime target_time, std::string_view source,
                                  QueryTime source_time, std::string_view fixed) const;

  /// Same walk as Lookup, without computing the transform. Never throws; the error says why not,
  /// with tf2's canTransform texts.
  Status CanTransform(std::string_view target, std::string_view source, TimePoint time) const;
  Status CanTransformLatest(std::string_view target, std::string_view source) const;
  Status CanTransform(std::string_view target, std::string_view source, QueryTime time) const;
  Status CanTransform(std::string_view target, QueryTime target_time, std::string_view source,
                      QueryTime source_time, std::string_view fixed) const;

  /// Every frame that has data, sorted by name.
  std::vector<FrameInfo> Frames() const;
  std::optional<FrameId> FindFrame(std::string_view name) const;

  /// Forgets every dynamic frame that has been silent for longer than `horizon`: no sample has
  /// *arrived* for it (by the options' arrival_clock, which `now` must come from) since
  /// now − horizon. Sample stamps play no part, so a frame in simulated time (stamps near 0) stays
  /// while it is fed, and a frame once stamped far in the future goes once it falls silent. A
  /// dynamic frame emptied by Clear() goes too. A forgotten frame reports as unknown, and its memory
  /// is reclaimed. Static frames are kept. Returns how many were removed.
  std::size_t RemoveStaleFrames(SteadyTime now, Duration horizon);
  /// Empties every dynamic history (static edges stay), as tf2's clear().
  void Clear();

  /// Calls `callback` once the lookup (target, source, time) becomes possible (kAvailable), can
  /// never become possible because its time fell out of the cache (kImpossible), or on
  /// CancelTransformableRequest (kCancelled). If it is possible now, the callback runs before this
  /// returns and 0 is returned. Unknown frames are allowed. Requests are indexed by the frames
  /// they depend on, so a Set only re-tests requests that it can affect. Callbacks run on the
  /// thread that called Set, after the graph's locks are released; they must not block.
  using TransformableCallback = std::function<void(Transformability)>;
  std::uint64_t AddTransformableRequest(std::string_view target, std::string_view source, QueryTime time,
                                        TransformableCallback callback);
  /// Returns false if the request had already completed.
  bool CancelTransformableRequest(std::uint64_t handle);

  const FrameGraphOptions& options() const { return options_; }

 private:
  class Impl;
  FrameGraphOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace framegraph::core
