#pragma once

// Field-by-field comparison of two readings of one Request sample (an in-place view's and
// Cyclone's deserialiser's), for the fuzz targets that hold one against the other. Only what
// RequestView reads is compared: lookups and can_transforms.
#include <cstdint>
#include <cstring>

#include "framegraph.h"

namespace framegraph::fuzz {

inline bool SameString(const char* a, const char* b) { return std::strcmp(a, b) == 0; }

inline bool SameQuery(const framegraph_wire_QueryArgs& a, const framegraph_wire_QueryArgs& b) {
  if (!SameString(a.target, b.target) || !SameString(a.source, b.source) || a.time.sec != b.time.sec ||
      a.time.nanosec != b.time.nanosec || a.time_travel._length != b.time_travel._length) {
    return false;
  }
  if (a.time_travel._length == 0) return true;
  const auto& x = a.time_travel._buffer[0];
  const auto& y = b.time_travel._buffer[0];
  return x.source_time.sec == y.source_time.sec && x.source_time.nanosec == y.source_time.nanosec &&
         SameString(x.fixed_frame, y.fixed_frame);
}

/// Whether `view` (a request RequestView read) and `cyclone` carry the same header and ops.
inline bool SameRequest(const framegraph_wire_Request& view, const framegraph_wire_Request& cyclone) {
  if (view.header.client_hi != cyclone.header.client_hi || view.header.client_lo != cyclone.header.client_lo ||
      view.header.seq != cyclone.header.seq || view.ops._length != cyclone.ops._length) {
    return false;
  }
  for (std::uint32_t i = 0; i < view.ops._length; ++i) {
    const framegraph_wire_Op& a = view.ops._buffer[i];
    const framegraph_wire_Op& b = cyclone.ops._buffer[i];
    if (a._d != b._d) return false;
    if (!(a._d == 2 ? SameQuery(a._u.lookup, b._u.lookup) : SameQuery(a._u.can_transform, b._u.can_transform))) {
      return false;
    }
  }
  return true;
}

}  // namespace framegraph::fuzz
