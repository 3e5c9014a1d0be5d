#pragma once

// A topic type whose samples Cyclone keeps exactly as they arrived, unchecked, for a reader that
// takes them serialized (dds_takecdr) and checks them itself, later, on a thread of its choosing.
//
// Why: Cyclone's own sertype checks ("normalizes") each sample on its receive thread as the
// sample's last fragment lands: it walks every element. For a 4096-op request that walk is most
// of the 0.5-1.3 ms the receive thread then spends on it, and that thread is also the one that
// answers every other client's single lookup inline. One client's big batches then set everyone
// else's tail latency (tests/load/perf_notes.md, "Fairness"). With this type the receive thread
// only gathers the bytes; the request decoder validates a big request on its own low-priority
// thread, a small one is validated inline as before.
//
// Only the request reader uses it. Writers and the other readers keep Cyclone's generated
// sertype, and the wire is unchanged: a writer of the generated type matches this reader by type
// name (the bytes are the same XCDR), so nothing on the client side changes.

#include <cstddef>
#include <cstdint>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

namespace framegraph::transport {

/// Creates topic `name` of the type `desc` describes (a keyless type), with samples kept raw.
/// Returns the topic's handle, or a negative DDS return code. `desc` must outlive the topic.
dds_entity_t CreateRawSampleTopic(dds_entity_t participant, const dds_topic_descriptor_t& desc, const char* name);

/// Whether `sample` came from a reader of a topic CreateRawSampleTopic made.
bool IsRawSample(const ddsi_serdata* sample);

/// Checks a raw sample's bytes as Cyclone's own sertype would have on arrival: the encapsulation
/// header (plain XCDR1 or XCDR2, either byte order), then dds_stream_normalize over the data
/// (bounds, string terminators, sequence lengths, union discriminants, booleans). A big-endian
/// sample is byte-swapped in place and its header rewritten little-endian, so that readers of
/// the bytes see what Cyclone's own sertype would have kept. Idempotent; false if the bytes are
/// not a valid sample, or `sample` is not a raw one. Until it has returned true, ddsi_serdata_to_sample() on the sample fails.
/// Not thread-safe on one sample: call it from the one thread that owns the taken sample.
bool ValidateRawSample(ddsi_serdata* sample);

/// The raw sample type of `desc`, registered with no domain: for tests and fuzzing, which need
/// raw samples without a topic. Sample() makes one of `bytes` (the encapsulation header
/// included) as the receive thread would; the caller unrefs it (ddsi_serdata_unref) before this
/// type goes. Non-copyable.
class RawSampleTypeForTesting {
 public:
  explicit RawSampleTypeForTesting(const dds_topic_descriptor_t& desc);
  ~RawSampleTypeForTesting();
  RawSampleTypeForTesting(const RawSampleTypeForTesting&) = delete;
  RawSampleTypeForTesting& operator=(const RawSampleTypeForTesting&) = delete;

  ddsi_serdata* Sample(const unsigned char* bytes, std::size_t size) const;

 private:
  ddsi_sertype* type_;
};

}  // namespace framegraph::transport
