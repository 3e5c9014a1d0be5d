#include "framegraph/core/frame_name.h"

#include <cstdio>
#include <string>

#include "framegraph/core/format.h"
#include "framegraph/core/str_cat.h"
#include "utf8.h"

namespace framegraph::core {
namespace {

Status Invalid(std::string_view name, std::string_view rule) {
  return InvalidArgument(StrCat("frame name \"", EscapeForMessage(name), "\" is invalid: frame names ", rule));
}

/// "U+00A0 at byte 3".
std::string At(char32_t code_point, std::size_t pos) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "U+%04X at byte %zu", static_cast<unsigned>(code_point), pos);
  return buffer;
}

}  // namespace

Status ValidateFrameName(std::string_view name, std::size_t max_bytes) {
  if (name.empty()) return Invalid(name, "must not be empty");
  if (name.size() > max_bytes) {
    return Invalid(name, StrCat("must be at most ", std::to_string(max_bytes), " bytes, got ",
                                std::to_string(name.size())));
  }
  if (name.front() == '/') return Invalid(name, "must not start with '/'");
  for (std::size_t pos = 0; pos < name.size();) {
    const internal::DecodedChar c = internal::DecodeUtf8(name, pos);
    if (c.error != internal::Utf8Error::kNone) {
      return Invalid(name, StrCat("must be valid UTF-8 (", internal::Describe(c.error), " at byte ",
                                  std::to_string(pos), ")"));
    }
    if (c.code_point == 0) return Invalid(name, StrCat("must not contain NUL (at byte ", std::to_string(pos), ")"));
    if (internal::IsUnicodeWhitespace(c.code_point)) {
      return Invalid(name, StrCat("must not contain whitespace (", At(c.code_point, pos), ")"));
    }
    if (internal::IsControl(c.code_point)) {
      return Invalid(name, StrCat("must not contain control characters (", At(c.code_point, pos), ")"));
    }
    pos += c.length;
  }
  return Ok{};
}

Status ValidateAuthority(std::string_view authority) {
  if (authority.size() <= kMaxAuthorityBytes) return Ok{};
  return InvalidArgument(StrCat("authority \"", EscapeForMessage(authority), "\" is ", std::to_string(authority.size()),
                                " bytes long; at most ", std::to_string(kMaxAuthorityBytes), " are allowed"));
}

}  // namespace framegraph::core
