#pragma once

// The one number formatter of framegraph's texts.
//
// Rule: every number that a framegraph text shows (error messages of the core, of the JSON codec,
// of the CLI's argument checks) is written by FormatNumber: the *shortest* decimal text that reads
// back as exactly the same double (std::to_chars' shortest form: "0.1", "1e-12", "3.0000000000000004",
// "1e+300"), with "nan", "inf" and "-inf" for the non-finite values.
//
// Why shortest-round-trip and not a fixed precision for these human texts: a message quotes a
// number so that its reader can act on it, and a rounded number can say the opposite of the truth.
// With 3 significant digits, an orthonormality error of 1.0000000000000002e-06 against a tolerance
// of 1e-06 reads "1e-06 exceeds 1e-06"; the exact text shows by how little it failed. It also
// lets a user find the value they sent ("translation (1, nan, 0)") character for character.
//
// Two texts follow other, documented rules:
//  - times in tf2's own messages ("Requested time 4.000000 ...") use FormatSeconds (time.h):
//    tf2's "%.6f" seconds, kept for drop-in familiarity (docs/tf2_semantics.md);
//  - numbers *in JSON replies* are JSON values written by the JSON serializer with the same
//    shortest-round-trip digits; it spells integral doubles with ".0" ("2.0") so that they read
//    back as floating point (docs/batch.md, "Numbers in replies").
// Displays for people at a terminal (`framegraph lookup`'s fixed columns) are layout, not
// messages, and choose their own precision.

#include <string>
#include <string_view>

namespace framegraph::core {

/// Shortest text that reads back (strtod, std::from_chars) as exactly `value`; "nan", "inf",
/// "-inf" for non-finite values. -0.0 is "-0". Thread-safe, allocates only the result.
std::string FormatNumber(double value);

/// `text` with every byte that would make it unprintable or ambiguous inside double quotes written
/// as an escape: '"' and '\' as \" and \\, control bytes (C0, DEL), bytes that are not part of
/// valid UTF-8, and the C1 controls and Unicode whitespace other than U+0020 as \xNN per byte.
/// Valid printable UTF-8 is kept as is. At most `max_bytes` bytes of `text` are shown (cut at a
/// character boundary); a longer text ends in "...". Used to name frames in error messages.
std::string EscapeForMessage(std::string_view text, std::size_t max_bytes = 64);

}  // namespace framegraph::core
