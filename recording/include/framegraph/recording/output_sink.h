#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "framegraph/core/result.h"

namespace framegraph::recording {

/// Where a writer's bytes go. Contract: Write() appends all of `bytes` in order or returns an
/// error saying why not; after an error the sink is not used again. Close() makes the bytes
/// durable where that applies (a file: close(2)). Not thread-safe.
class OutputSink {
 public:
  OutputSink() = default;
  OutputSink(const OutputSink&) = delete;
  OutputSink& operator=(const OutputSink&) = delete;
  virtual ~OutputSink() = default;

  virtual core::Status Write(std::span<const std::uint8_t> bytes) = 0;
  virtual core::Status Close() = 0;
};

/// A file, created for writing. Refuses an existing file unless `overwrite`. Errors
/// (kInvalidArgument) name the path and the system's reason.
core::Result<std::unique_ptr<OutputSink>> OpenFileSink(const std::string& path, bool overwrite);

/// Bytes kept in memory (tests, fuzz seeds).
class MemorySink final : public OutputSink {
 public:
  explicit MemorySink(std::vector<std::uint8_t>& out) : out_(out) {}
  core::Status Write(std::span<const std::uint8_t> bytes) override {
    out_.insert(out_.end(), bytes.begin(), bytes.end());
    return core::Ok{};
  }
  core::Status Close() override { return core::Ok{}; }

 private:
  std::vector<std::uint8_t>& out_;
};

}  // namespace framegraph::recording
