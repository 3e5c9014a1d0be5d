#pragma once

// Strict UTF-8 decoding (RFC 3629) for the frame-name rule and for escaping names in messages.

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace framegraph::core::internal {

enum class Utf8Error : std::uint8_t {
  kNone,
  kUnexpectedContinuation,  ///< a byte 0x80-0xBF where a character must start
  kInvalidByte,             ///< 0xF8-0xFF: never part of UTF-8
  kTruncated,               ///< a lead byte without all of its continuation bytes
  kOverlong,                ///< a character encoded with more bytes than it needs (e.g. C0 80 for NUL)
  kSurrogate,               ///< U+D800-U+DFFF, reserved for UTF-16
  kTooLarge,                ///< beyond U+10FFFF
};

/// One decoded character: its code point and byte length, or an error (length 1: skip one byte).
struct DecodedChar {
  char32_t code_point = 0;
  std::size_t length = 1;
  Utf8Error error = Utf8Error::kNone;
};

/// Decodes the character that starts at text[pos]. Precondition: pos < text.size().
inline DecodedChar DecodeUtf8(std::string_view text, std::size_t pos) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const unsigned char lead = byte(pos);
  DecodedChar out;
  if (lead < 0x80) {
    out.code_point = lead;
    return out;
  }
  std::size_t length = 0;
  char32_t value = 0;
  char32_t smallest = 0;  // the smallest code point that needs `length` bytes
  if (lead < 0xC0) {
    out.error = Utf8Error::kUnexpectedContinuation;
    return out;
  } else if (lead < 0xE0) {
    length = 2;
    value = lead & 0x1FU;
    smallest = 0x80;
  } else if (lead < 0xF0) {
    length = 3;
    value = lead & 0x0FU;
    smallest = 0x800;
  } else if (lead < 0xF8) {
    length = 4;
    value = lead & 0x07U;
    smallest = 0x10000;
  } else {
    out.error = Utf8Error::kInvalidByte;
    return out;
  }
  if (text.size() - pos < length) {
    out.error = Utf8Error::kTruncated;
    return out;
  }
  for (std::size_t i = 1; i < length; ++i) {
    const unsigned char c = byte(pos + i);
    if ((c & 0xC0U) != 0x80U) {
      out.error = Utf8Error::kTruncated;
      return out;
    }
    value = (value << 6) | (c & 0x3FU);
  }
  if (value < smallest) {
    out.error = Utf8Error::kOverlong;
  } else if (value >= 0xD800 && value <= 0xDFFF) {
    out.error = Utf8Error::kSurrogate;
  } else if (value > 0x10FFFF) {
    out.error = Utf8Error::kTooLarge;
  } else {
    out.code_point = value;
    out.length = length;
  }
  return out;
}

/// What the error means, for messages: "overlong encoding", ...
inline std::string_view Describe(Utf8Error error) {
  switch (error) {
    case Utf8Error::kNone: return "no error";
    case Utf8Error::kUnexpectedContinuation: return "unexpected continuation byte";
    case Utf8Error::kInvalidByte: return "byte that never occurs in UTF-8";
    case Utf8Error::kTruncated: return "truncated multi-byte sequence";
    case Utf8Error::kOverlong: return "overlong encoding";
    case Utf8Error::kSurrogate: return "UTF-16 surrogate code point";
    case Utf8Error::kTooLarge: return "code point beyond U+10FFFF";
  }
  return "invalid UTF-8";
}

/// Unicode's White_Space property (PropList.txt): U+0009-000D, 0020, 0085, 00A0, 1680,
/// 2000-200A, 2028, 2029, 202F, 205F, 3000.
inline bool IsUnicodeWhitespace(char32_t c) {
  return (c >= 0x09 && c <= 0x0D) || c == 0x20 || c == 0x85 || c == 0xA0 || c == 0x1680 ||
         (c >= 0x2000 && c <= 0x200A) || c == 0x2028 || c == 0x2029 || c == 0x202F || c == 0x205F || c == 0x3000;
}

/// The C0 controls, DEL and the C1 controls (general category Cc).
inline bool IsControl(char32_t c) { return c < 0x20 || (c >= 0x7F && c <= 0x9F); }

}  // namespace framegraph::core::internal
