#pragma once

// Wire samples read in place from their serialized bytes, for what nearly every call is: a request
// of lookups and can_transforms (RequestView, on the server), and its reply (ReplyView, on the
// client). Cyclone's deserialiser builds a heap sample for each
// request (every string a malloc, the Op union walked by the type interpreter) and the server
// frees it again after the wire mapping has copied what it needs: ~5,000 instructions of the
// ~17,000 the server spends on a lookup (callgrind, framegraph-service-bench); a reply costs the
// client ~5,000 of its ~30,000 the same way. Read here, the same framegraph_wire_Request (or
// _Reply) points into the bytes instead, and FromWire sees exactly what Cyclone would have handed
// it. Anything else (another op or result kind, more than kMaxOps, another encoding, anything
// malformed) is left to Cyclone's deserialiser.
#include <array>
#include <cstddef>
#include <cstdint>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include "framegraph.h"

namespace framegraph::transport {

/// The serialized bytes of a sample taken with dds_takecdr (the encapsulation header included),
/// referenced in place for as long as this lives; empty if Cyclone could not give a reference.
class SerializedBytes {
 public:
  explicit SerializedBytes(ddsi_serdata* sample) : sample_(sample) {
    if (ddsi_serdata_to_ser_ref(sample, 0, ddsi_serdata_size(sample), &ref_) == nullptr) ref_ = {};
  }
  ~SerializedBytes() {
    if (ref_.iov_base != nullptr) ddsi_serdata_to_ser_unref(sample_, &ref_);
  }
  SerializedBytes(const SerializedBytes&) = delete;
  SerializedBytes& operator=(const SerializedBytes&) = delete;

  const unsigned char* data() const { return static_cast<const unsigned char*>(ref_.iov_base); }
  std::size_t size() const { return ref_.iov_base == nullptr ? 0 : ref_.iov_len; }

 private:
  ddsi_serdata* sample_;
  ddsrt_iovec_t ref_{};
};

/// Cyclone's way, for what the views do not read: `sample` deserialised into a fresh Sample (never
/// one a previous sample used: Cyclone's deserialiser would reuse its strings, unsafe when a union
/// member changed type), handed to `use`, its contents freed after, even if `use` throws. False,
/// and `use` not called, if Cyclone refuses the bytes.
template <class Sample, class Use>
bool WithDeserialized(ddsi_serdata* sample, const dds_topic_descriptor_t& desc, Use&& use) {
  Sample deserialized{};
  struct Free {
    Sample* p;
    const dds_topic_descriptor_t* desc;
    ~Free() { dds_sample_free(p, desc, DDS_FREE_CONTENTS); }
  } const free_contents{&deserialized, &desc};
  if (!ddsi_serdata_to_sample(sample, &deserialized, nullptr, nullptr)) return false;
  use(static_cast<const Sample&>(deserialized));
  return true;
}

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

/// A Reply of up to kMaxResults errors, lookups (and wait_for_transform), can_transforms, sets,
/// stream acknowledgements and pongs, as RequestView reads requests.
class ReplyView {
 public:
  static constexpr std::uint32_t kMaxResults = 8;

  ReplyView() = default;
  ReplyView(const ReplyView&) = delete;
  ReplyView& operator=(const ReplyView&) = delete;

  /// As RequestView::Read, for a Reply.
  bool Read(const unsigned char* ser, std::size_t size);

  const framegraph_wire_Reply& reply() const { return reply_; }

 private:
  framegraph_wire_Reply reply_{};
  std::array<framegraph_wire_ResultBody, kMaxResults> results_;
  std::array<framegraph_wire_ErrorInfo, kMaxResults> reasons_;
};

}  // namespace framegraph::transport
