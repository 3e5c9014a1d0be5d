#include "framegraph/server/shared_memory.h"

#include <ctime>
#include <stdexcept>

namespace framegraph::server {

std::unique_ptr<SharedMemoryGraph> SharedMemoryGraph::Create(const config::ServerConfig& cfg,
                                                             const ServerLimits& limits, spdlog::logger& log) {
  const config::SharedMemory& c = cfg.shared_memory();
  if (!c.enabled()) return nullptr;
  core::Result<std::string> name =
      transport::SegmentName(static_cast<int>(cfg.domain_id()), c.instance().empty() ? "default" : c.instance());
  core::SegmentCapacity capacity;
  if (c.has_max_frames()) capacity.max_frames = c.max_frames();
  if (c.has_history()) capacity.history = c.history();
  capacity.max_name_bytes = static_cast<std::uint32_t>(limits.max_frame_name_bytes);
  core::Result<std::size_t> bytes = core::SegmentBytes(capacity);
  if (!name || !bytes) {  // LoadConfig refuses both; a config built in code may not have been loaded
    throw std::invalid_argument("config: shared_memory: " + (!name ? name.error().message : bytes.error().message));
  }
  transport::ShmSegmentOwner::Options options;
  options.name = *name;
  options.bytes = *bytes;
  options.group = c.group();
  options.beat_wait = 3 * kBeatPeriod;
  core::Result<std::unique_ptr<transport::ShmSegmentOwner>> owner = transport::ShmSegmentOwner::Create(options);
  if (!owner) {
    log.warn("{}; serving over DDS only", owner.error().message);
    return nullptr;
  }
  std::unique_ptr<SharedMemoryGraph> g(new SharedMemoryGraph());
  g->owner_ = std::move(*owner);
  // A new generation on every start: clients mapping a previous server's segment see it change.
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  const auto generation = static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(now.tv_nsec);
  g->writer_ = std::make_unique<core::SegmentWriter>(g->owner_->data(), g->owner_->size(), capacity, generation,
                                                     limits.cache_time);
  g->writer_->Beat(transport::MonotonicNs());
  log.info("shared memory: /dev/shm{} ({} MiB: {} frames × {} samples, generation {})", g->owner_->name(),
           g->owner_->size() >> 20, capacity.max_frames, capacity.history, generation);
  return g;
}

void SharedMemoryGraph::Beat(spdlog::logger& log) {
  writer_->Beat(transport::MonotonicNs());
  if (const std::uint64_t refused = writer_->frames_refused(); refused != logged_refused_) {
    log.warn("shared memory {} is full: {} frame(s) refused so far (shared_memory.max_frames); clients answer "
             "from DDS until the server restarts with more",
             owner_->name(), refused);
    logged_refused_ = refused;
  }
  if (const std::uint64_t t = writer_->history_truncations(); t - logged_truncations_ >= 1000 ||
                                                               (logged_truncations_ == 0 && t > 0)) {
    log.warn("shared memory {}: {} sample(s) dropped from full rings so far (shared_memory.history): lookups "
             "older than those rings hold go to DDS",
             owner_->name(), t);
    logged_truncations_ = t;
  }
}

void SharedMemoryGraph::Close() { writer_->Close(); }

}  // namespace framegraph::server
