#pragma once

// A client's reader of its server's shared-memory segment (docs/shared-memory.md): maps
// /dev/shm/framegraph.<domain>.<instance> read-only, follows the server's generations, and answers
// calls made only of read-only core requests from memory, as the service would.
//
// Staleness: a segment is used only while its header says live, its heartbeat is younger than
// stale_after and its writer never refused a frame. A stale or closed segment is unmapped and
// the name opened again (at most every kRemapInterval): a restarted server's new generation is
// found by itself.
//
// Thread-safety: Call may run concurrently from any number of threads; the mapping in use is
// shared (a std::shared_ptr) so a remap never unmaps memory another thread is reading.

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "framegraph/core/segment.h"
#include "framegraph/core/service.h"
#include "framegraph/transport/shm.h"

namespace framegraph::client::internal {

class ShmReader {
 public:
  ShmReader(int domain, const std::string& instance, std::chrono::milliseconds stale_after);

  /// The results of `ops` from the segment, or nullopt if this call must go to the service: an op
  /// that is not a read-only core request, a value the DDS wire could not carry (the service path
  /// gives that error), no usable segment, or an op the segment cannot answer exactly.
  std::optional<std::vector<core::ServiceResult>> Call(const std::vector<core::ServiceOp>& ops);
  /// Why the latest call that went to the service was not answered from memory.
  std::string why_not() const;
  /// Calls answered from memory, and segments mapped (the first and every new generation).
  std::uint64_t answered() const { return answered_.load(std::memory_order_relaxed); }
  std::uint64_t mappings() const { return mappings_.load(std::memory_order_relaxed); }

  static constexpr std::chrono::milliseconds kRemapInterval{20};
  /// Times a refused op is read again (after a yield) before the call goes to the service.
  static constexpr int kTornCallRetries = 3;

 private:
  struct Mapped {
    transport::ShmMapping mapping;
    core::SegmentView view;
  };
  bool Usable(const Mapped& m) const;
  std::shared_ptr<const Mapped> Current();
  void SetWhyNot(std::string why);

  std::string name_;
  std::string name_error_;
  std::int64_t stale_after_ns_;
  std::atomic<std::shared_ptr<const Mapped>> current_;
  std::mutex remap_mu_;
  std::chrono::steady_clock::time_point next_remap_{};
  mutable std::mutex why_mu_;
  std::string why_not_;
  std::atomic<std::uint64_t> answered_{0};
  std::atomic<std::uint64_t> mappings_{0};
};

}  // namespace framegraph::client::internal
