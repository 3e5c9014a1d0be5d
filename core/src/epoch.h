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

// Fences. ThreadSanitizer does not model std::atomic_thread_fence (g++ rejects it under
// -fsanitize=thread), so TSAN builds use the equivalent that TSAN does understand:
//  - acquire/release fences emit no instruction on x86 (TSO) anyway, only a compiler barrier,
//    which atomic_signal_fence provides; every shared datum is itself a std::atomic, so TSAN
//    sees no data race either way;
//  - the seq_cst fence becomes a seq_cst read-modify-write on a private atomic (a full barrier
//    on x86: lock-prefixed).
inline void AcquireFence() {
#if defined(__SANITIZE_THREAD__)
  std::atomic_signal_fence(std::memory_order_acquire);
#else
  std::atomic_thread_fence(std::memory_order_acquire);
#endif
}
inline void ReleaseFence() {
#if defined(__SANITIZE_THREAD__)
  std::atomic_signal_fence(std::memory_order_release);
#else
  std::atomic_thread_fence(std::memory_order_release);
#endif
}
inline void FullFence(std::atomic<std::uint64_t>& scratch) {
#if defined(__SANITIZE_THREAD__)
  scratch.fetch_add(0, std::memory_order_seq_cst);
#else
  (void)scratch;
  std::atomic_thread_fence(std::memory_order_seq_cst);
#endif
}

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
  // 128 bytes: a line plus its adjacent-line-prefetch buddy, so two readers never share either.
  struct alignas(128) Slot {
    std::atomic<std::uint64_t> epoch{0};  ///< 0: not reading
    std::atomic<bool> claimed{false};
  };
  Slot slots_[kSlots];
  alignas(128) std::atomic<std::uint64_t> global_{1};
  alignas(128) std::atomic<std::uint64_t> overflow_readers_{0};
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
