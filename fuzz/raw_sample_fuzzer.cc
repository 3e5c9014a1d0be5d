// libFuzzer target: the request reader's raw samples (transport/src/raw_sample_type.h), the bytes
// of a request exactly as a peer sent them, encapsulation header included. Any bytes: making the
// sample, checking it (ValidateRawSample) and reading a checked one must never touch memory
// outside it. A sample the check passes must deserialize, the check must pass it again unchanged,
// and where the in-place reader (RequestView) reads it too, both readings must agree.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include "framegraph.h"
#include "raw_sample_type.h"
#include "same_request.h"
#include "wire_view.h"

namespace {

void Check(bool ok) {
  if (!ok) std::abort();  // a finding
}

std::vector<unsigned char> Bytes(ddsi_serdata* d) {
  std::vector<unsigned char> out(ddsi_serdata_size(d));
  ddsi_serdata_to_ser(d, 0, out.size(), out.data());
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const framegraph::transport::RawSampleTypeForTesting type(framegraph_wire_Request_desc);
  ddsi_serdata* d = type.Sample(data, size);
  Check(d != nullptr);
  Check(ddsi_serdata_size(d) == size && Bytes(d) == std::vector<unsigned char>(data, data + size));
  framegraph_wire_Request out{};
  if (!framegraph::transport::ValidateRawSample(d)) {
    Check(!ddsi_serdata_to_sample(d, &out, nullptr, nullptr));  // unchecked bytes are never read
    ddsi_serdata_unref(d);
    return 0;
  }
  const std::vector<unsigned char> checked = Bytes(d);
  Check(framegraph::transport::ValidateRawSample(d) && Bytes(d) == checked);
  Check(ddsi_serdata_to_sample(d, &out, nullptr, nullptr));
  framegraph::transport::RequestView view;
  if (view.Read(checked.data(), checked.size())) Check(framegraph::fuzz::SameRequest(view.request(), out));
  dds_sample_free(&out, &framegraph_wire_Request_desc, DDS_FREE_CONTENTS);
  ddsi_serdata_unref(d);
  return 0;
}
