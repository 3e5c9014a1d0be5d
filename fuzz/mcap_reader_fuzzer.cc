// libFuzzer target: the MCAP reader, the CDR codec and the recording loader on arbitrary bytes.
// Nothing may crash, hang, leak or read out of bounds (ASan + UBSan in the fuzz build); every
// input must come back as a value or an error. Seeds: fuzz/corpus/mcap/ (fuzz/README.md).
#include <cstddef>
#include <cstdint>
#include <span>

#include "framegraph/recording/cdr.h"
#include "framegraph/recording/mcap_reader.h"
#include "framegraph/recording/recording_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace framegraph::recording;
  const std::span<const std::uint8_t> bytes(data, size);
  framegraph::core::Result<McapReader> reader = McapReader::Open(bytes);
  if (reader.ok()) {
    McapReader::Visitor visitor;
    visitor.on_message = [](const mcap::MessageView& m) {
      // Every payload through both decoders, whatever its channel claims to be.
      (void)DecodeRosTfMessage(m.data);
      (void)DecodeWireTransformBatch(m.data);
      return framegraph::core::Status(framegraph::core::Ok{});
    };
    (void)reader->ReadAll(visitor);
    (void)reader->ReadIndexed({}, [](const mcap::MessageView&) { return framegraph::core::Status(framegraph::core::Ok{}); });
    for (const mcap::MetadataIndex& index : reader->summary().metadata_indexes) (void)reader->ReadMetadata(index);
    (void)LoadRecording(bytes);
  }
  // The codec on the raw input too: a payload is as hostile as a file.
  (void)DecodeRosTfMessage(bytes);
  (void)DecodeWireTransformBatch(bytes);
  return 0;
}
