#include "framegraph/core/format.h"

#include <charconv>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

namespace framegraph::core {
namespace {

TEST(FormatNumberTest, ShortestTextThatRoundTrips) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(1e-12), "1e-12");
  EXPECT_EQ(FormatNumber(2.0), "2");
  EXPECT_EQ(FormatNumber(-0.0), "-0");
  EXPECT_EQ(FormatNumber(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(FormatNumber(1e300), "1e+300");
  EXPECT_EQ(FormatNumber(123456789012345678.0), "123456789012345680");
  // Just over a tolerance reads as just over it, not as equal to it (a 3-digit format said
  // "1e-06 exceeds 1e-06").
  EXPECT_EQ(FormatNumber(std::nextafter(1e-6, 1.0)), "1.0000000000000002e-06");
}

TEST(FormatNumberTest, NonFiniteValuesAreSpelledOut) {
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(FormatNumber(HUGE_VAL), "inf");
  EXPECT_EQ(FormatNumber(-HUGE_VAL), "-inf");
}

TEST(FormatNumberTest, EveryDoubleReadsBackExactly) {
  std::mt19937_64 rng(12);
  for (int i = 0; i < 100000; ++i) {
    double value = 0;
    const std::uint64_t bits = rng();
    static_assert(sizeof value == sizeof bits);
    std::memcpy(&value, &bits, sizeof value);
    if (!std::isfinite(value)) continue;
    const std::string text = FormatNumber(value);
    double back = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), back);
    ASSERT_EQ(ec, std::errc()) << text;
    ASSERT_EQ(end, text.data() + text.size()) << text;
    ASSERT_EQ(std::memcmp(&back, &value, sizeof value), 0) << text;
  }
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::denorm_min()), "5e-324");
  EXPECT_EQ(FormatNumber(-std::numeric_limits<double>::min()), "-2.2250738585072014e-308");
}

TEST(EscapeForMessageTest, KeepsPrintableUtf8AndEscapesTheRest) {
  EXPECT_EQ(EscapeForMessage("base_link"), "base_link");
  EXPECT_EQ(EscapeForMessage("caméra_1"), "caméra_1");                 // printable UTF-8 stays
  EXPECT_EQ(EscapeForMessage("a b"), "a b");                           // U+0020 is visible inside quotes
  EXPECT_EQ(EscapeForMessage("a\tb\n"), "a\\x09b\\x0A");               // C0
  EXPECT_EQ(EscapeForMessage(std::string("a\0b", 3)), "a\\x00b");      // NUL
  EXPECT_EQ(EscapeForMessage("a\x7f"), "a\\x7F");                      // DEL
  EXPECT_EQ(EscapeForMessage("a\xC2\x85"), "a\\xC2\\x85");             // C1 (NEL)
  EXPECT_EQ(EscapeForMessage("a\xC2\xA0z"), "a\\xC2\\xA0z");           // U+00A0 no-break space
  EXPECT_EQ(EscapeForMessage("a\xE3\x80\x80z"), "a\\xE3\\x80\\x80z");  // U+3000 ideographic space
  EXPECT_EQ(EscapeForMessage("\xC0\x80"), "\\xC0\\x80");               // overlong NUL: byte by byte
  EXPECT_EQ(EscapeForMessage("x\xFF"), "x\\xFF");                      // never UTF-8
  EXPECT_EQ(EscapeForMessage("say \"hi\" \\o/"), "say \\\"hi\\\" \\\\o/");
}

TEST(EscapeForMessageTest, CutsLongTextsAtACharacterBoundary) {
  EXPECT_EQ(EscapeForMessage(std::string(64, 'a')), std::string(64, 'a'));
  EXPECT_EQ(EscapeForMessage(std::string(65, 'a')), std::string(64, 'a') + "...");
  EXPECT_EQ(EscapeForMessage(std::string(20'000'000, 'a')).size(), 67U);
  // "é" is 2 bytes: 63 'a' + "é" is 65 bytes; the "é" does not fit in 64 and is not cut in half.
  EXPECT_EQ(EscapeForMessage(std::string(63, 'a') + "é"), std::string(63, 'a') + "...");
  EXPECT_EQ(EscapeForMessage("abcdef", 3), "abc...");
}

}  // namespace
}  // namespace framegraph::core
