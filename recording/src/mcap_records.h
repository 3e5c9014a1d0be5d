#pragma once

// Serialising and parsing the MCAP records (internal to the library). Writers append a whole
// record (opcode, length, content); parsers take a record's content and the file offset of the
// record, and name that offset in every error.

#include <cstdint>
#include <span>

#include "byte_io.h"
#include "framegraph/core/result.h"
#include "framegraph/recording/mcap_format.h"

namespace framegraph::recording::internal {

void WriteHeader(ByteWriter& w, const mcap::Header& r);
void WriteFooter(ByteWriter& w, const mcap::Footer& r);
void WriteSchema(ByteWriter& w, const mcap::Schema& r);
void WriteChannel(ByteWriter& w, const mcap::Channel& r);
/// A Message record; `data` is the payload.
void WriteMessage(ByteWriter& w, std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                  std::uint64_t publish_time, std::span<const std::uint8_t> data);
void WriteChunkIndex(ByteWriter& w, const mcap::ChunkIndex& r);
void WriteStatistics(ByteWriter& w, const mcap::Statistics& r);
void WriteMetadata(ByteWriter& w, const mcap::Metadata& r);
void WriteMetadataIndex(ByteWriter& w, const mcap::MetadataIndex& r);
void WriteSummaryOffset(ByteWriter& w, const mcap::SummaryOffset& r);
void WriteDataEnd(ByteWriter& w, std::uint32_t data_section_crc);

/// One record located in a byte range: its opcode, content, and file offset (of the opcode byte).
struct RawRecord {
  std::uint8_t opcode = 0;
  std::span<const std::uint8_t> content;
  std::uint64_t offset = 0;
  std::uint64_t size() const { return 9 + content.size(); }
};

/// Reads the record at bytes[pos] (bytes start at file offset `base`). Errors name the offset and
/// say "truncated" when the declared length runs past the end of `bytes`; `where` names the
/// region ("data section", "chunk at offset 123", ...).
core::Result<RawRecord> NextRecord(std::span<const std::uint8_t> bytes, std::size_t pos, std::uint64_t base,
                                   std::string_view where);

core::Result<mcap::Header> ParseHeader(const RawRecord& r);
core::Result<mcap::Footer> ParseFooter(const RawRecord& r);
core::Result<mcap::Schema> ParseSchema(const RawRecord& r);
core::Result<mcap::Channel> ParseChannel(const RawRecord& r);
core::Result<mcap::MessageView> ParseMessage(const RawRecord& r);
core::Result<mcap::ChunkIndex> ParseChunkIndex(const RawRecord& r);
core::Result<mcap::Statistics> ParseStatistics(const RawRecord& r);
core::Result<mcap::Metadata> ParseMetadata(const RawRecord& r);
core::Result<mcap::MetadataIndex> ParseMetadataIndex(const RawRecord& r);
core::Result<mcap::SummaryOffset> ParseSummaryOffset(const RawRecord& r);
core::Result<std::uint32_t> ParseDataEnd(const RawRecord& r);

/// A Chunk record's fields; `records` is the (uncompressed) records field, `records_offset` its
/// file offset.
struct ChunkView {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  std::span<const std::uint8_t> records;
  std::uint64_t records_offset = 0;
};
core::Result<ChunkView> ParseChunk(const RawRecord& r);

/// A Message Index record: (log_time, offset in the chunk's records) per message.
struct MessageIndexView {
  std::uint16_t channel_id = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;
};
core::Result<MessageIndexView> ParseMessageIndex(const RawRecord& r);
void WriteMessageIndex(ByteWriter& w, std::uint16_t channel_id,
                       std::span<const std::pair<std::uint64_t, std::uint64_t>> entries);

/// A format error (ErrorCode::kParse) with `message`.
core::Error FormatError(std::string message);

}  // namespace framegraph::recording::internal
