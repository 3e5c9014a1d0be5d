#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "framegraph/core/result.h"

namespace framegraph::recording {

/// A regular file mapped read-only into memory, so a reader can work on its bytes without
/// copying them. Move-only; unmaps on destruction.
class MappedFile {
 public:
  /// Errors (kInvalidArgument) name the path and the reason (missing, a directory, ...).
  static core::Result<MappedFile> Open(const std::string& path);
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile();

  std::span<const std::uint8_t> bytes() const { return {data_, size_}; }
  const std::string& path() const { return path_; }

 private:
  MappedFile(const std::uint8_t* data, std::size_t size, std::string path)
      : data_(data), size_(size), path_(std::move(path)) {}
  void Unmap() noexcept;

  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  std::string path_;
};

}  // namespace framegraph::recording
