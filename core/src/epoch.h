#pragma once

// Epoch-based reclamation for the frame graph's lock-free readers.
//
// Readers announce themselves in a per-thread slot (one cache line each, so two readers never
// write the same line) before they load any shared pointer, and clear the slot when done. A writer
// that unlinks an object tags it with the current global epoch G and advances the epoch; the object
// may be freed once no slot holds an epoch <= G. The announce is a relaxed store followed by a
// seq_cst fence, matched by a seq_cst fence on the writer side before it scans the slots: either
// the writer sees the reader's slot, or the reader sees the unlinked state.
//
// The domain is process-wide (all FrameGraphs share the slots), so a thread needs one slot no
// matter how many graphs it reads. A thread keeps its slot until it exits. If all kSlots slots are
// taken, readers fall back to a shared counter (correct, only slower).

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace framegraph::core::internal {

class EpochDomain {
 public:
  static constexpr std::size_t kSlots = 256;

  /// The process-wide domain (never destroyed, so thread-exit code may still use it).
  static EpochDomain& Global();

  EpochDomain(const EpochDomain&) = delete;
  EpochDomain& operator=(const EpochDomain&) = delete;

  /// Reader side. Re-entrant on one thread (only the outermost pair announces).
  void Enter();
  void Exit();

  /// Writer side: call after unlinking objects; returns the epoch to tag them with.
  std::uint64_t RetireEpoch() { return global_.fetch_add(1, std::memory_order_acq_rel); }
  /// Objects tagged with an epoch below this value are no longer reachable by any reader.
  std::uint64_t SafeBelow() const;

  /// Used by the thread-local slot holder.
  int ClaimSlot();
  void ReleaseSlot(int index);

 private:
  EpochDomain() = default;
  struct alignas(64) Slot {
    std::atomic<std::uint64_t> epoch{0};  ///< 0: not reading
    std::atomic<bool> claimed{false};
  };
  Slot slots_[kSlots];
  alignas(64) std::atomic<std::uint64_t> global_{1};
  alignas(64) std::atomic<std::uint64_t> overflow_readers_{0};
};

/// RAII reader section.
class EpochGuard {
 public:
  EpochGuard() { EpochDomain::Global().Enter(); }
  ~EpochGuard() { EpochDomain::Global().Exit(); }
  EpochGuard(const EpochGuard&) = delete;
  EpochGuard& operator=(const EpochGuard&) = delete;
};

}  // namespace framegraph::core::internal
