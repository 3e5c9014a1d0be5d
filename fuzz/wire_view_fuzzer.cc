// libFuzzer target: transport::RequestView and ReplyView, which read lookup requests (on the
// server) and their replies (on the client) in place from their CDR bytes. The first input byte
// picks which; the rest are the data. Any bytes: a view must never read outside them. Where
// Cyclone's own checker (dds_stream_normalize_data) accepts the same bytes and the view reads them
// too, both must give the same fields.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include "framegraph.h"
#include "same_request.h"
#include "wire_view.h"

namespace {

void Check(bool ok) {
  if (!ok) std::abort();  // a finding: the view and Cyclone disagree
}

bool SameError(const framegraph_wire_ErrorInfo& a, const framegraph_wire_ErrorInfo& b) {
  return a.code == b.code && a.extrapolation == b.extrapolation && framegraph::fuzz::SameString(a.message, b.message);
}

/// Cyclone's reading of `data` as a `desc` sample into `out`, as on receipt; false if it refuses.
bool CycloneReads(const std::uint8_t* data, std::size_t size, const dds_topic_descriptor_t& desc, void* out,
                  std::vector<unsigned char>& copy) {
  if (size > 0xffffff) return false;
  copy.assign(data, data + size);
  std::uint32_t offset = 0;
  if (dds_stream_normalize_data(reinterpret_cast<char*>(copy.data()), &offset, static_cast<std::uint32_t>(size),
                                false, 1, desc.m_ops) == nullptr) {
    return false;  // bytes the reader never hands over
  }
  dds_istream_t is;
  dds_istream_init(&is, static_cast<std::uint32_t>(size), copy.data(), 1);
  dds_stream_read(&is, static_cast<char*>(out), desc.m_ops);
  dds_istream_fini(&is);
  return true;
}

void Request(const std::vector<unsigned char>& ser, const std::uint8_t* data, std::size_t size) {
  framegraph::transport::RequestView view;
  if (!view.Read(ser.data(), ser.size())) return;
  framegraph_wire_Request cyclone{};
  std::vector<unsigned char> copy;
  if (!CycloneReads(data, size, framegraph_wire_Request_desc, &cyclone, copy)) return;
  Check(framegraph::fuzz::SameRequest(view.request(), cyclone));
  dds_sample_free(&cyclone, &framegraph_wire_Request_desc, DDS_FREE_CONTENTS);
}

void Reply(const std::vector<unsigned char>& ser, const std::uint8_t* data, std::size_t size) {
  framegraph::transport::ReplyView view;
  if (!view.Read(ser.data(), ser.size())) return;
  framegraph_wire_Reply cyclone{};
  std::vector<unsigned char> copy;
  if (!CycloneReads(data, size, framegraph_wire_Reply_desc, &cyclone, copy)) return;
  const framegraph_wire_Reply& r = view.reply();
  Check(r.client_hi == cyclone.client_hi && r.client_lo == cyclone.client_lo && r.seq == cyclone.seq &&
        r.results._length == cyclone.results._length);
  for (std::uint32_t i = 0; i < r.results._length; ++i) {
    const framegraph_wire_ResultBody& a = r.results._buffer[i];
    const framegraph_wire_ResultBody& b = cyclone.results._buffer[i];
    Check(a._d == b._d);
    if (a._d == 0) Check(SameError(a._u.error, b._u.error));
    if (a._d == 2) {
      Check(a._u.lookup.stamp.sec == b._u.lookup.stamp.sec && a._u.lookup.stamp.nanosec == b._u.lookup.stamp.nanosec &&
            std::memcmp(&a._u.lookup.transform, &b._u.lookup.transform, sizeof(a._u.lookup.transform)) == 0);
    }
    if (a._d == 3) {
      Check(a._u.can_transform.reason._length == b._u.can_transform.reason._length);
      if (a._u.can_transform.reason._length == 1) {
        Check(SameError(a._u.can_transform.reason._buffer[0], b._u.can_transform.reason._buffer[0]));
      }
    }
  }
  dds_sample_free(&cyclone, &framegraph_wire_Reply_desc, DDS_FREE_CONTENTS);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool reply = (data[0] & 1) != 0;
  ++data;
  --size;
  // The header the views want (CDR_LE), then the data.
  std::vector<unsigned char> ser(4 + size, 0);
  ser[1] = 0x01;
  if (size > 0) std::memcpy(ser.data() + 4, data, size);
  if (reply) {
    Reply(ser, data, size);
  } else {
    Request(ser, data, size);
  }
  return 0;
}
