#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace framegraph::recording {

/// CRC-32 as MCAP uses it (and zlib, PNG, Ethernet): the reflected polynomial 0xEDB88320, initial
/// value 0xFFFFFFFF, final XOR 0xFFFFFFFF. Crc32("123456789") == 0xCBF43926.
///
/// Incremental: Update() any number of times, then value(). Copyable value type.
class Crc32 {
 public:
  Crc32() = default;
  void Update(std::span<const std::uint8_t> bytes);
  /// The CRC of everything passed to Update so far.
  std::uint32_t value() const { return state_ ^ 0xFFFFFFFFu; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

/// One-shot CRC-32 of `bytes`.
std::uint32_t ComputeCrc32(std::span<const std::uint8_t> bytes);

}  // namespace framegraph::recording
