#pragma once

// Frame ids and names for the frame graph.
//  - Frames live at stable addresses, found by id through a chunked array of atomic pointers
//    (chunks are allocated once and never move), and by name through an insert-only open-addressing
//    hash table whose slots are atomic pointers to the (immutable-named) frames.
//  - The table grows, or drops a removed frame, by building a new table and publishing its pointer;
//    the old table and removed frames are retired through the Reclaimer (epoch-based).
// Readers (holding an EpochGuard) never lock; writers hold the graph's writer mutex.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "epoch.h"
#include "hot_path.h"
#include "time_cache.h"

namespace framegraph::core::internal {

/// Writer-side list of unlinked objects, freed once no reader can hold them.
class Reclaimer {
 public:
  Reclaimer() = default;
  ~Reclaimer() {
    for (auto& item : items_) item.second();
  }
  Reclaimer(const Reclaimer&) = delete;
  Reclaimer& operator=(const Reclaimer&) = delete;

  template <typename T>
  void Retire(T* object) {
    if (object == nullptr) return;
    items_.emplace_back(EpochDomain::Global().RetireEpoch(), [object] { delete object; });
  }
  template <typename T>
  void RetireArray(T* objects) {
    if (objects == nullptr) return;
    items_.emplace_back(EpochDomain::Global().RetireEpoch(), [objects] { delete[] objects; });
  }
  /// Frees what is safe to free now.
  void Collect() {
    if (items_.empty()) return;
    const std::uint64_t safe_below = EpochDomain::Global().SafeBelow();
    std::size_t kept = 0;
    for (auto& item : items_) {
      if (item.first < safe_below) {
        item.second();
      } else {
        items_[kept++] = std::move(item);
      }
    }
    items_.resize(kept);
  }
  std::size_t pending() const { return items_.size(); }

 private:
  std::vector<std::pair<std::uint64_t, std::function<void()>>> items_;
};

inline std::uint64_t HashName(std::string_view name) {
  std::uint64_t h = 14695981039346656037ULL;  // FNV-1a
  for (const char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h ^ (h >> 29);
}

class FrameTable {
 public:
  static constexpr std::uint32_t kChunkBits = 10;
  static constexpr std::uint32_t kChunkSize = 1U << kChunkBits;
  static constexpr std::uint32_t kMaxChunks = 4096;  ///< 4 Mi frame ids over the graph's life

  FrameTable() : names_(new NameTable(16)) {}
  ~FrameTable() {
    for (auto& chunk : chunks_) {
      std::atomic<Frame*>* c = chunk.load(std::memory_order_relaxed);
      if (c == nullptr) continue;
      for (std::uint32_t i = 0; i < kChunkSize; ++i) delete c[i].load(std::memory_order_relaxed);
      delete[] c;
    }
    delete names_.load(std::memory_order_relaxed);
  }
  FrameTable(const FrameTable&) = delete;
  FrameTable& operator=(const FrameTable&) = delete;

  // ---- Readers ----
  FRAMEGRAPH_HOT_INLINE const Frame* Get(FrameId id) const {
    // The first chunk's pointer has its own member: its address does not depend on `id`, so a
    // walk loads it alongside the previous link's reads instead of after them (the walk is a
    // chain of dependent loads: each link's parent id comes from the link before).
    const std::atomic<Frame*>* chunk =
        id < kChunkSize ? first_chunk_.load(std::memory_order_acquire)
                        : chunks_[(id >> kChunkBits) & (kMaxChunks - 1)].load(std::memory_order_acquire);
    if (chunk == nullptr) return nullptr;
    return chunk[id & (kChunkSize - 1)].load(std::memory_order_acquire);
  }
  FRAMEGRAPH_HOT_INLINE const Frame* Find(std::string_view name) const {
    const std::uint64_t h = HashName(name);
    const NameTable* t = names_.load(std::memory_order_acquire);
    for (std::uint64_t i = h & t->mask;; i = (i + 1) & t->mask) {
      const Frame* f = t->slots[i].load(std::memory_order_acquire);
      if (f == nullptr) return nullptr;
      if (f->hash() == h && f->name() == name) return f;
    }
  }
  /// Frames that exist now (writer-only: read under the writer lock).
  std::uint64_t live_w() const { return live_; }
  /// One past the largest id handed out.
  FrameId end_id() const { return next_id_.load(std::memory_order_acquire); }

  // ---- Writer ----
  Frame* GetMutable(FrameId id) { return const_cast<Frame*>(Get(id)); }
  /// Creates a frame; nullptr if ids are exhausted.
  Frame* Create(std::string_view name, Reclaimer& reclaimer) {
    const FrameId id = next_id_.load(std::memory_order_relaxed);
    if ((id >> kChunkBits) >= kMaxChunks) return nullptr;
    auto& chunk_ptr = chunks_[id >> kChunkBits];
    std::atomic<Frame*>* chunk = chunk_ptr.load(std::memory_order_relaxed);
    if (chunk == nullptr) {
      chunk = new std::atomic<Frame*>[kChunkSize];
      for (std::uint32_t i = 0; i < kChunkSize; ++i) chunk[i].store(nullptr, std::memory_order_relaxed);
      chunk_ptr.store(chunk, std::memory_order_release);
      if ((id >> kChunkBits) == 0) first_chunk_.store(chunk, std::memory_order_release);
    }
    auto* frame = new Frame(id, std::string(name), HashName(name));
    chunk[id & (kChunkSize - 1)].store(frame, std::memory_order_release);
    next_id_.store(id + 1, std::memory_order_release);
    ++live_;
    NameTable* t = names_.load(std::memory_order_relaxed);
    if (live_ * 2 > t->mask + 1) {
      Rebuild((t->mask + 1) * 2, reclaimer);
    } else {
      Insert(*t, frame);
    }
    return frame;
  }
  /// Unlinks frames (their names then report unknown) and retires them.
  void Remove(const std::vector<FrameId>& ids, Reclaimer& reclaimer) {
    std::vector<Frame*> removed;
    for (const FrameId id : ids) {
      std::atomic<Frame*>* chunk = chunks_[id >> kChunkBits].load(std::memory_order_relaxed);
      if (chunk == nullptr) continue;
      Frame* frame = chunk[id & (kChunkSize - 1)].load(std::memory_order_relaxed);
      if (frame == nullptr) continue;
      chunk[id & (kChunkSize - 1)].store(nullptr, std::memory_order_release);
      removed.push_back(frame);
      --live_;
    }
    if (removed.empty()) return;
    Rebuild(names_.load(std::memory_order_relaxed)->mask + 1, reclaimer);
    for (Frame* frame : removed) reclaimer.Retire(frame);
  }

 private:
  struct NameTable {
    explicit NameTable(std::uint64_t capacity)
        : mask(capacity - 1), slots(std::make_unique<std::atomic<Frame*>[]>(capacity)) {}
    const std::uint64_t mask;
    std::unique_ptr<std::atomic<Frame*>[]> slots;
  };

  static void Insert(NameTable& t, Frame* frame) {
    for (std::uint64_t i = frame->hash() & t.mask;; i = (i + 1) & t.mask) {
      if (t.slots[i].load(std::memory_order_relaxed) == nullptr) {
        t.slots[i].store(frame, std::memory_order_release);
        return;
      }
    }
  }
  void Rebuild(std::uint64_t capacity, Reclaimer& reclaimer) {
    auto* t = new NameTable(capacity);
    const FrameId end = next_id_.load(std::memory_order_relaxed);
    for (FrameId id = 1; id < end; ++id) {
      if (Frame* f = GetMutable(id)) Insert(*t, f);
    }
    NameTable* old = names_.exchange(t, std::memory_order_acq_rel);
    reclaimer.Retire(old);
  }

  std::atomic<std::atomic<Frame*>*> chunks_[kMaxChunks] = {};
  std::atomic<std::atomic<Frame*>*> first_chunk_{nullptr};  ///< chunks_[0], for Get's fast path
  std::atomic<NameTable*> names_;
  std::atomic<FrameId> next_id_{1};
  std::uint64_t live_ = 0;  ///< writer-only
};

}  // namespace framegraph::core::internal
