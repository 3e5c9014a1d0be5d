// The frame-name rule (issue 11 §5): every rule and boundary, each failing with its own text.
#include "framegraph/core/frame_name.h"

#include <string>

#include <gtest/gtest.h>

#include "framegraph/core/frame_graph.h"

namespace framegraph::core {
namespace {

std::string Why(std::string_view name, std::size_t max_bytes = kDefaultMaxFrameNameBytes) {
  const Status s = ValidateFrameName(name, max_bytes);
  if (s.ok()) return "ok";
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  return s.error().message;
}

TEST(FrameNameTest, OrdinaryNamesAreValid) {
  for (const char* name : {"base_link", "map", "a", "robot1/laser", "laser.frame-2", "ü", "カメラ", "🤖_arm"}) {
    EXPECT_EQ(Why(name), "ok") << name;
  }
  EXPECT_EQ(Why("\xF4\x8F\xBF\xBF"), "ok");  // U+10FFFF, the last code point
}

TEST(FrameNameTest, EmptyAndLeadingSlash) {
  EXPECT_EQ(Why(""), "frame name \"\" is invalid: frame names must not be empty");
  EXPECT_EQ(Why("/map"), "frame name \"/map\" is invalid: frame names must not start with '/'");
  EXPECT_EQ(Why("map/"), "ok");
}

TEST(FrameNameTest, LengthBoundaryIsInBytes) {
  EXPECT_EQ(Why(std::string(1024, 'a')), "ok");
  EXPECT_EQ(Why(std::string(1025, 'a')),
            "frame name \"" + std::string(64, 'a') +
                "...\" is invalid: frame names must be at most 1024 bytes, got 1025");
  // 512 two-byte characters are 1024 bytes; one more byte is too many.
  std::string two_byte;
  for (int i = 0; i < 512; ++i) two_byte += "é";
  EXPECT_EQ(Why(two_byte), "ok");
  EXPECT_NE(Why(two_byte + "a").find("must be at most 1024 bytes, got 1025"), std::string::npos);
  // The limit is a parameter (FrameGraphOptions::max_frame_name_bytes).
  EXPECT_EQ(Why("abcd", 4), "ok");
  EXPECT_NE(Why("abcde", 4).find("must be at most 4 bytes, got 5"), std::string::npos);
  // A 20 MB name gives a short message.
  EXPECT_LT(Why(std::string(20'000'000, 'x')).size(), 200U);
}

TEST(FrameNameTest, InvalidUtf8) {
  const auto why = [](std::string_view name) { return Why(name); };
  EXPECT_EQ(why("a\xC0\x80"),
            "frame name \"a\\xC0\\x80\" is invalid: frame names must be valid UTF-8 (overlong encoding at byte 1)");
  EXPECT_NE(why("\xE0\x80\xAF").find("(overlong encoding at byte 0)"), std::string::npos);      // overlong '/'
  EXPECT_NE(why("\xF0\x80\x80\x80").find("(overlong encoding at byte 0)"), std::string::npos);  // overlong NUL
  EXPECT_NE(why("ab\xED\xA0\x80").find("(UTF-16 surrogate code point at byte 2)"), std::string::npos);  // U+D800
  EXPECT_NE(why("\xED\xBF\xBF").find("(UTF-16 surrogate code point at byte 0)"), std::string::npos);    // U+DFFF
  EXPECT_NE(why("\xF4\x90\x80\x80").find("(code point beyond U+10FFFF at byte 0)"), std::string::npos); // U+110000
  EXPECT_NE(why("\xF5\x80\x80\x80").find("(code point beyond U+10FFFF at byte 0)"), std::string::npos);
  EXPECT_NE(why("a\x80").find("(unexpected continuation byte at byte 1)"), std::string::npos);
  EXPECT_NE(why("a\xC3").find("(truncated multi-byte sequence at byte 1)"), std::string::npos);
  EXPECT_NE(why("a\xE2\x82z").find("(truncated multi-byte sequence at byte 1)"), std::string::npos);
  EXPECT_NE(why("\xFF").find("(byte that never occurs in UTF-8 at byte 0)"), std::string::npos);
  EXPECT_NE(why("\xF8\x88\x80\x80\x80").find("(byte that never occurs in UTF-8 at byte 0)"), std::string::npos);
  // The boundaries that are valid.
  EXPECT_EQ(why("\xC2\x80" "a"), "frame name \"\\xC2\\x80a\" is invalid: frame names must not contain control "
                                 "characters (U+0080 at byte 0)");  // valid UTF-8, but C1
  EXPECT_EQ(why("\xE0\xA0\x80"), "ok");      // U+0800, the first 3-byte character
  EXPECT_EQ(why("\xED\x9F\xBF"), "ok");      // U+D7FF, just below the surrogates
  EXPECT_EQ(why("\xEE\x80\x80"), "ok");      // U+E000, just above
  EXPECT_EQ(why("\xF0\x90\x80\x80"), "ok");  // U+10000, the first 4-byte character
}

TEST(FrameNameTest, NulIsRefused) {
  EXPECT_EQ(Why(std::string("base\0link", 9)),
            "frame name \"base\\x00link\" is invalid: frame names must not contain NUL (at byte 4)");
}

TEST(FrameNameTest, ControlCharactersAreRefused) {
  EXPECT_EQ(Why("a\x01"),
            "frame name \"a\\x01\" is invalid: frame names must not contain control characters (U+0001 at byte 1)");
  EXPECT_NE(Why("a\x1B[31m").find("(U+001B at byte 1)"), std::string::npos);  // an ANSI escape
  EXPECT_NE(Why("a\x7F").find("control characters (U+007F at byte 1)"), std::string::npos);
  EXPECT_NE(Why("a\xC2\x9F").find("control characters (U+009F at byte 1)"), std::string::npos);
  EXPECT_EQ(Why("a\xC2\xA1"), "ok");  // U+00A1, the first character after C1 and NBSP
}

TEST(FrameNameTest, EveryUnicodeWhitespaceIsRefused) {
  // The White_Space property, each as UTF-8.
  const char* kSpaces[] = {"\t", "\n", "\v", "\f", "\r", " ", "\xC2\x85", "\xC2\xA0", "\xE1\x9A\x80",
                           "\xE2\x80\x80", "\xE2\x80\x81", "\xE2\x80\x82", "\xE2\x80\x83", "\xE2\x80\x84",
                           "\xE2\x80\x85", "\xE2\x80\x86", "\xE2\x80\x87", "\xE2\x80\x88", "\xE2\x80\x89",
                           "\xE2\x80\x8A", "\xE2\x80\xA8", "\xE2\x80\xA9", "\xE2\x80\xAF", "\xE2\x81\x9F",
                           "\xE3\x80\x80"};
  for (const char* space : kSpaces) {
    const std::string why = Why(std::string("a") + space + "b");
    EXPECT_NE(why.find("frame names must not contain whitespace (U+"), std::string::npos) << why;
    EXPECT_NE(why.find(" at byte 1)"), std::string::npos) << why;
  }
  EXPECT_EQ(Why("a\xE2\x80\x8B" "b"), "ok");  // U+200B zero width space has no White_Space property
  EXPECT_EQ(Why("a\xC2\xA0z"),
            "frame name \"a\\xC2\\xA0z\" is invalid: frame names must not contain whitespace (U+00A0 at byte 1)");
  EXPECT_NE(Why("a\xE3\x80\x80").find("(U+3000 at byte 1)"), std::string::npos);
}

TEST(FrameNameTest, FrameGraphSetAppliesTheRuleWithItsLimit) {
  FrameGraphOptions options;
  options.max_frame_name_bytes = 8;
  FrameGraph g(options);
  EXPECT_TRUE(g.Set("w", "12345678", kTimeZero, RigidTransform(), true).ok());
  const Status too_long = g.Set("w", "123456789", kTimeZero, RigidTransform(), true);
  ASSERT_FALSE(too_long.ok());
  EXPECT_EQ(too_long.error().message,
            "child frame name \"123456789\" is invalid: frame names must be at most 8 bytes, got 9");
  const Status nul = g.Set(std::string_view("w\0x", 3), "c", kTimeZero, RigidTransform(), true);
  ASSERT_FALSE(nul.ok());
  EXPECT_EQ(nul.error().message, "parent frame name \"w\\x00x\" is invalid: frame names must not contain NUL (at byte 1)");
  EXPECT_FALSE(g.FindFrame(std::string_view("w\0x", 3)).has_value());
  EXPECT_FALSE(g.FindFrame("c").has_value());
  ASSERT_EQ(g.Frames().size(), 1U);
  EXPECT_EQ(g.Frames()[0].name, "12345678");
}

TEST(AuthorityTest, BoundedTo256Bytes) {
  EXPECT_TRUE(ValidateAuthority("").ok());
  EXPECT_TRUE(ValidateAuthority(std::string(256, 'g')).ok());
  const Status s = ValidateAuthority(std::string(257, 'g'));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.error().message, "authority \"" + std::string(64, 'g') + "...\" is 257 bytes long; at most 256 are allowed");
  FrameGraph g;
  EXPECT_FALSE(g.Set("w", "a", kTimeZero, RigidTransform(), true, std::string(300, 'g')).ok());
  EXPECT_TRUE(g.Frames().empty());
  EXPECT_TRUE(g.Set("w", "a", kTimeZero, RigidTransform(), true, std::string(256, 'g')).ok());
  EXPECT_EQ(g.Frames().at(0).authority, std::string(256, 'g'));
}

}  // namespace
}  // namespace framegraph::core
