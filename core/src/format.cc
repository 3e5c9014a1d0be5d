#include "framegraph/core/format.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

#include "utf8.h"

namespace framegraph::core {

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // The longest shortest-round-trip double is 24 characters ("-2.2250738585072014e-308").
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  // Cannot fail with 32 bytes; keep the formatter total anyway.
  if (ec != std::errc()) return "?";
  return std::string(buffer, end);
}

std::string EscapeForMessage(std::string_view text, std::size_t max_bytes) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  out.reserve(std::min(text.size(), max_bytes) + 8);
  const auto escape_bytes = [&](std::size_t pos, std::size_t length) {
    for (std::size_t i = pos; i < pos + length; ++i) {
      const auto b = static_cast<unsigned char>(text[i]);
      out += "\\x";
      out += kHex[b >> 4];
      out += kHex[b & 0xFU];
    }
  };
  std::size_t pos = 0;
  while (pos < text.size()) {
    const internal::DecodedChar c = internal::DecodeUtf8(text, pos);
    if (pos + c.length > max_bytes) {
      out += "...";
      break;
    }
    if (c.error != internal::Utf8Error::kNone) {
      escape_bytes(pos, 1);
    } else if (c.code_point == '"' || c.code_point == '\\') {
      out += '\\';
      out += static_cast<char>(c.code_point);
    } else if (internal::IsControl(c.code_point) ||
               (c.code_point != ' ' && internal::IsUnicodeWhitespace(c.code_point))) {
      escape_bytes(pos, c.length);
    } else {
      out.append(text.substr(pos, c.length));
    }
    pos += c.length;
  }
  return out;
}

}  // namespace framegraph::core
