#pragma once

// The JSON-lines codec of `framegraph batch`: one request per line in, one reply per line out.
// The contract (every op, field, default, unit and error code) is docs/batch.md.
//
// Both `batch --local` and the remote batch use this codec around the same core::Execute():
//   local:  ParseLine → core::Execute → FormatReply
//   remote: ParseLine → DDS request → service runs core::Execute → DDS reply → FormatReply
// so the two print byte-identical replies by construction.
//
// Thread-safety: every function is pure and reentrant.

#include <optional>
#include <string>
#include <string_view>

#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"

namespace framegraph::client {

/// One parsed request line.
struct ParsedLine {
  /// The request's "id" exactly as the line spelled it (`7`, `"abc"`, `123456789012345678901234567890`,
  /// `1.50`, `"\u0041"`), when the line was a JSON object with a valid id; echoed into the reply by
  /// FormatReply byte for byte. It is kept even when `request` is an error, so a client can match
  /// the error to its request.
  std::optional<std::string> id;
  /// The request, or kParse (the line does not follow the request grammar: not JSON, not an
  /// object, unknown op or field, missing field, wrong type, duplicate key) or kInvalidArgument (a
  /// well-formed field with a value out of its domain, e.g. a time beyond year 2262, or NaN from a
  /// more lenient parser: core::CheckFinite's and core::TimeFromSeconds's texts). Messages name
  /// the field, e.g. `field "translation.x" must be a number, got string`.
  core::Result<core::Request> request;
};

/// Parses one line (without its '\n'; a trailing '\r' is ignored). A blank line is kParse.
ParsedLine ParseLine(std::string_view line);

/// ParseLine without the id.
core::Result<core::Request> ParseRequestLine(std::string_view line);

/// Formats `reply` as one line of compact JSON, without a trailing newline. Doubles are printed
/// in their shortest form that reads back to the same double, so replies compare exactly. `id`,
/// if given, is JSON text from ParsedLine::id and is written as the reply's "id" as it is, right
/// after "ok"; a text that is not a JSON string or number is written as a JSON string.
std::string FormatReply(const core::Reply& reply, const std::optional<std::string>& id = std::nullopt);

}  // namespace framegraph::client
