#pragma once

// The frame-name rule and the authority bound: the one definition every entry point applies (JSON
// `set`, the DDS transform topics, ROS 2 rt/tf and rt/tf_static, the server configuration), so a
// name is accepted or refused the same way wherever it comes from. docs/conventions.md, "Frame
// names", states the rule for users.

#include <cstddef>
#include <string_view>

#include "framegraph/core/result.h"

namespace framegraph::core {

/// Default of FrameGraphOptions::max_frame_name_bytes.
inline constexpr std::size_t kDefaultMaxFrameNameBytes = 1024;

/// Longest accepted authority (who set a sample, e.g. a DDS writer GUID, 32 hex digits). Longer
/// ones are refused, not cut: an authority is shown back to users (frames, TF_OLD_DATA texts), and
/// a cut one would name nobody. 256 bytes leave room for a node name or a URI.
inline constexpr std::size_t kMaxAuthorityBytes = 256;

/// A frame name is valid when it is
///  - not empty, and at most `max_bytes` bytes long;
///  - not starting with '/' (tf2 strips one; framegraph refuses it, so "/a" and "a" never both exist);
///  - valid UTF-8 (RFC 3629: no overlong encodings, no surrogates U+D800-U+DFFF, nothing beyond
///    U+10FFFF, no stray or truncated bytes);
///  - free of NUL, of every control character (C0 U+0000-001F, DEL U+007F, C1 U+0080-009F) and of
///    Unicode whitespace (the White_Space property: U+0009-000D, 0020, 0085, 00A0, 1680,
///    2000-200A, 2028, 2029, 202F, 205F, 3000).
/// Checked in that order. The error (kInvalidArgument) names the frame, escaped so the message is
/// printable (bad bytes as \xNN; names longer than 64 bytes shown cut, with "..."), and the rule it
/// breaks with the offending character's position, e.g.
///   frame name "a\xC2\xA0b" is invalid: frame names must not contain whitespace (U+00A0 at byte 1)
/// Thread-safe; O(size).
Status ValidateFrameName(std::string_view name, std::size_t max_bytes = kDefaultMaxFrameNameBytes);

/// At most kMaxAuthorityBytes bytes; any content. Error (kInvalidArgument) gives the length.
Status ValidateAuthority(std::string_view authority);

}  // namespace framegraph::core
