#pragma once

// POSIX shared memory for the frame-graph segment (framegraph/core/segment.h): its name, the
// server's read-write object and a client's read-only mapping. docs/shared-memory.md.
//
// The name is "/framegraph.<domain>.<instance>" (so it lives at /dev/shm/framegraph.<domain>.<instance>):
// one segment per server instance on a host, found by every client of that domain.

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "framegraph/core/result.h"

namespace framegraph::transport {

/// The segment name of `instance` on DDS domain `domain`. kInvalidArgument unless the instance is
/// 1-64 of [A-Za-z0-9_-] and the domain 0-232.
core::Result<std::string> SegmentName(int domain, std::string_view instance);

/// Whether a segment of `bytes` fits in `free_bytes` of its filesystem (/dev/shm). The error
/// (kInvalidArgument) names the segment, both sizes and what to change: sharedMemory.maxFrames or
/// .history, or the container's shm size (Docker's and Podman's default /dev/shm is 64 MiB, less
/// than the default segment).
core::Status CheckSegmentFits(const std::string& name, std::size_t bytes, std::uint64_t free_bytes);

/// CLOCK_MONOTONIC in ns: the segment heartbeat's clock (one per host, containers included).
std::int64_t MonotonicNs();

/// The server's segment: a fresh shared-memory object mapped read-write. The object is unlinked
/// and unmapped on destruction (if the name still names this object).
class ShmSegmentOwner {
 public:
  struct Options {
    std::string name;
    std::size_t bytes = 0;
    /// Group that may read it ("" = the process's own). Mode is 0640: the owner writes, the group
    /// reads, nobody else.
    std::string group;
    /// An existing object whose heartbeat moves within this long belongs to a live server:
    /// refused. One that does not (its server was killed) is replaced.
    std::chrono::milliseconds beat_wait{300};
  };
  /// Creates the object (replacing a stale one of that name), reserves its whole size in the
  /// filesystem, sets its mode and group and maps it. Errors (kInvalidArgument) say which step
  /// failed and why (errno text), that a live server already owns the name, or that the
  /// filesystem has too little room (CheckSegmentFits's text).
  ///
  /// Why reserve: a tmpfs object sized with ftruncate alone is sparse, and the first store to a
  /// page past the filesystem's limit raises SIGBUS in the writer, at some random Set long after
  /// the start. posix_fallocate takes every page up front, so a too-small /dev/shm fails here.
  static core::Result<std::unique_ptr<ShmSegmentOwner>> Create(const Options& options);
  ~ShmSegmentOwner();
  ShmSegmentOwner(const ShmSegmentOwner&) = delete;
  ShmSegmentOwner& operator=(const ShmSegmentOwner&) = delete;

  void* data() const { return data_; }
  std::size_t size() const { return size_; }
  const std::string& name() const { return name_; }

 private:
  ShmSegmentOwner() = default;
  std::string name_;
  void* data_ = nullptr;
  std::size_t size_ = 0;
  dev_t dev_ = 0;
  ino_t inode_ = 0;
};

/// A client's read-only view of a segment: opened O_RDONLY and mapped PROT_READ, so no reader can
/// write a byte of it (a store faults). Move-only.
class ShmMapping {
 public:
  /// kInvalidArgument naming the object and the reason (no such object, permission, empty).
  static core::Result<ShmMapping> Open(const std::string& name);
  ShmMapping(ShmMapping&& other) noexcept;
  ShmMapping& operator=(ShmMapping&& other) noexcept;
  ~ShmMapping();

  const void* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  ShmMapping() = default;
  void Reset();
  const void* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace framegraph::transport
