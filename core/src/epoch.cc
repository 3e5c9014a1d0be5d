#include "epoch.h"

namespace framegraph::core::internal {

namespace {

struct ThreadSlot {
  int index = -2;  ///< -2: not yet claimed; -1: no slot free, use the overflow counter
  int depth = 0;
  ~ThreadSlot() {
    if (index >= 0) EpochDomain::Global().ReleaseSlot(index);
  }
};

thread_local ThreadSlot t_slot;

}  // namespace

EpochDomain& EpochDomain::Global() {
  static EpochDomain* const domain = new EpochDomain();  // intentionally leaked: see header
  return *domain;
}

int EpochDomain::ClaimSlot() {
  for (std::size_t i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!slots_[i].claimed.load(std::memory_order_relaxed) &&
        slots_[i].claimed.compare_exchange_strong(expected, true, std::memory_order_acq_rel)) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

void EpochDomain::ReleaseSlot(int index) {
  Slot& slot = slots_[static_cast<std::size_t>(index)];
  slot.epoch.store(0, std::memory_order_release);
  slot.claimed.store(false, std::memory_order_release);
}

void EpochDomain::Enter() {
  ThreadSlot& ts = t_slot;
  if (ts.depth++ > 0) return;
  if (ts.index == -2) ts.index = ClaimSlot();
  if (ts.index >= 0) {
    slots_[static_cast<std::size_t>(ts.index)].epoch.store(global_.load(std::memory_order_acquire),
                                                           std::memory_order_relaxed);
  } else {
    overflow_readers_.fetch_add(1, std::memory_order_relaxed);
  }
  FullFence(slots_[ts.index >= 0 ? static_cast<std::size_t>(ts.index) : 0].epoch);
}

void EpochDomain::Exit() {
  ThreadSlot& ts = t_slot;
  if (--ts.depth > 0) return;
  if (ts.index >= 0) {
    slots_[static_cast<std::size_t>(ts.index)].epoch.store(0, std::memory_order_release);
  } else {
    overflow_readers_.fetch_sub(1, std::memory_order_release);
  }
}

std::uint64_t EpochDomain::SafeBelow() const {
  FullFence(const_cast<std::atomic<std::uint64_t>&>(global_));
  if (overflow_readers_.load(std::memory_order_acquire) != 0) return 0;
  std::uint64_t safe = global_.load(std::memory_order_acquire);
  for (const Slot& slot : slots_) {
    const std::uint64_t e = slot.epoch.load(std::memory_order_acquire);
    if (e != 0 && e < safe) safe = e;
  }
  return safe;
}

}  // namespace framegraph::core::internal
