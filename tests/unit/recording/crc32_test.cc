#include "framegraph/recording/crc32.h"

#include <random>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

namespace framegraph::recording {
namespace {

std::span<const std::uint8_t> Bytes(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// The textbook bit-at-a-time definition, to check the table-driven one against.
std::uint32_t ReferenceCrc32(std::span<const std::uint8_t> bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}

TEST(Crc32Test, KnownValues) {
  EXPECT_EQ(ComputeCrc32(Bytes("")), 0u);
  EXPECT_EQ(ComputeCrc32(Bytes("123456789")), 0xCBF43926u);  // the CRC-32 check value
  EXPECT_EQ(ComputeCrc32(Bytes("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
}

TEST(Crc32Test, MatchesTheBitwiseDefinitionAtEveryLengthAndSplit) {
  std::mt19937 rng(7);
  std::vector<std::uint8_t> data(300);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  for (std::size_t n = 0; n <= data.size(); ++n) {
    const auto part = std::span<const std::uint8_t>(data).first(n);
    ASSERT_EQ(ComputeCrc32(part), ReferenceCrc32(part)) << "length " << n;
    const std::size_t split = n == 0 ? 0 : rng() % n;
    Crc32 crc;
    crc.Update(part.first(split));
    crc.Update(part.subspan(split));
    ASSERT_EQ(crc.value(), ReferenceCrc32(part)) << "length " << n << " split at " << split;
  }
}

}  // namespace
}  // namespace framegraph::recording
