#pragma once

// A Request sample read in place from its serialized bytes, for the requests nearly every client
// sends: lookups and can_transforms only. Cyclone's deserialiser builds a heap sample for each
// request (every string a malloc, the Op union walked by the type interpreter) and the server
// frees it again after the wire mapping has copied what it needs: ~5,000 instructions of the
// ~17,000 the server spends on a lookup (callgrind, framegraph-service-bench). Read here, the
// same framegraph_wire_Request points into the bytes instead, and FromWire sees exactly what
// Cyclone would have handed it. Anything else (another op kind, more than kMaxOps ops, another
// encoding, anything malformed) is left to Cyclone's deserialiser.
#include <array>
#include <cstddef>
#include <cstdint>

#include "framegraph.h"

namespace framegraph::transport {

class RequestView {
 public:
  /// Requests of more ops go through Cyclone's deserialiser (batches are not latency-bound).
  static constexpr std::uint32_t kMaxOps = 8;

  RequestView() = default;
  RequestView(const RequestView&) = delete;
  RequestView& operator=(const RequestView&) = delete;

  /// Reads `ser`, a request as Cyclone serialized it: the 4-byte encapsulation header, then the
  /// data. Only plain little-endian CDR (XCDR1, the representation of these @final types) is read.
  /// False: not a request of lookups and can_transforms this reads; request() is then unusable.
  /// The bytes must outlive every use of request(): its strings point into them.
  bool Read(const unsigned char* ser, std::size_t size);

  const framegraph_wire_Request& request() const { return request_; }

 private:
  framegraph_wire_Request request_{};
  // Not value-initialised: only the ops read are filled in, and only they are referenced.
  std::array<framegraph_wire_Op, kMaxOps> ops_;
  std::array<framegraph_wire_TimeTravelArgs, kMaxOps> time_travel_;
};

}  // namespace framegraph::transport
