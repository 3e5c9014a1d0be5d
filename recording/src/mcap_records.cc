#include "mcap_records.h"

#include <cstdio>

namespace framegraph::recording::internal {

using core::StrCat;

core::Error FormatError(std::string message) {
  return core::Error{core::ErrorCode::kParse, std::move(message), core::ExtrapolationKind::kNone};
}

namespace {

constexpr std::uint8_t Op(mcap::Opcode op) { return static_cast<std::uint8_t>(op); }

std::string At(std::uint64_t offset) { return std::to_string(offset); }

/// Turns a field reader's state into the parsed record or its error.
template <typename T>
core::Result<T> Finish(const ByteReader& in, T value) {
  if (!in.ok()) return FormatError(in.error());
  return value;
}

/// A reader of a record's content fields.
ByteReader Fields(const RawRecord& r) { return ByteReader(r.content, r.offset + 9, RecordContext{r.opcode, r.offset}); }

}  // namespace

}  // namespace framegraph::recording::internal

namespace framegraph::recording::mcap {

std::string OpcodeName(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader: return "Header";
    case Opcode::kFooter: return "Footer";
    case Opcode::kSchema: return "Schema";
    case Opcode::kChannel: return "Channel";
    case Opcode::kMessage: return "Message";
    case Opcode::kChunk: return "Chunk";
    case Opcode::kMessageIndex: return "Message Index";
    case Opcode::kChunkIndex: return "Chunk Index";
    case Opcode::kAttachment: return "Attachment";
    case Opcode::kAttachmentIndex: return "Attachment Index";
    case Opcode::kStatistics: return "Statistics";
    case Opcode::kMetadata: return "Metadata";
    case Opcode::kMetadataIndex: return "Metadata Index";
    case Opcode::kSummaryOffset: return "Summary Offset";
    case Opcode::kDataEnd: return "Data End";
  }
  char text[32];
  std::snprintf(text, sizeof text, "unknown opcode 0x%02x", opcode);
  return text;
}

}  // namespace framegraph::recording::mcap

namespace framegraph::recording::internal {

void WriteHeader(ByteWriter& w, const mcap::Header& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kHeader));
  w.String(r.profile);
  w.String(r.library);
  w.EndRecord(at);
}

void WriteFooter(ByteWriter& w, const mcap::Footer& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kFooter));
  w.U64(r.summary_start);
  w.U64(r.summary_offset_start);
  w.U32(r.summary_crc);
  w.EndRecord(at);
}

void WriteSchema(ByteWriter& w, const mcap::Schema& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kSchema));
  w.U16(r.id);
  w.String(r.name);
  w.String(r.encoding);
  w.String(r.data);  // uint32 length-prefixed bytes: the same layout as a String
  w.EndRecord(at);
}

void WriteChannel(ByteWriter& w, const mcap::Channel& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kChannel));
  w.U16(r.id);
  w.U16(r.schema_id);
  w.String(r.topic);
  w.String(r.message_encoding);
  w.StringMap(r.metadata);
  w.EndRecord(at);
}

void WriteMessage(ByteWriter& w, std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                  std::uint64_t publish_time, std::span<const std::uint8_t> data) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kMessage));
  w.U16(channel_id);
  w.U32(sequence);
  w.U64(log_time);
  w.U64(publish_time);
  w.Bytes(data);
  w.EndRecord(at);
}

void WriteChunkIndex(ByteWriter& w, const mcap::ChunkIndex& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kChunkIndex));
  w.U64(r.message_start_time);
  w.U64(r.message_end_time);
  w.U64(r.chunk_start_offset);
  w.U64(r.chunk_length);
  w.U16U64Map(r.message_index_offsets);
  w.U64(r.message_index_length);
  w.String(r.compression);
  w.U64(r.compressed_size);
  w.U64(r.uncompressed_size);
  w.EndRecord(at);
}

void WriteStatistics(ByteWriter& w, const mcap::Statistics& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kStatistics));
  w.U64(r.message_count);
  w.U16(r.schema_count);
  w.U32(r.channel_count);
  w.U32(r.attachment_count);
  w.U32(r.metadata_count);
  w.U32(r.chunk_count);
  w.U64(r.message_start_time);
  w.U64(r.message_end_time);
  w.U16U64Map(r.channel_message_counts);
  w.EndRecord(at);
}

void WriteMetadata(ByteWriter& w, const mcap::Metadata& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kMetadata));
  w.String(r.name);
  w.StringMap(r.metadata);
  w.EndRecord(at);
}

void WriteMetadataIndex(ByteWriter& w, const mcap::MetadataIndex& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kMetadataIndex));
  w.U64(r.offset);
  w.U64(r.length);
  w.String(r.name);
  w.EndRecord(at);
}

void WriteSummaryOffset(ByteWriter& w, const mcap::SummaryOffset& r) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kSummaryOffset));
  w.U8(r.group_opcode);
  w.U64(r.group_start);
  w.U64(r.group_length);
  w.EndRecord(at);
}

void WriteDataEnd(ByteWriter& w, std::uint32_t data_section_crc) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kDataEnd));
  w.U32(data_section_crc);
  w.EndRecord(at);
}

void WriteMessageIndex(ByteWriter& w, std::uint16_t channel_id,
                       std::span<const std::pair<std::uint64_t, std::uint64_t>> entries) {
  const std::size_t at = w.BeginRecord(Op(mcap::Opcode::kMessageIndex));
  w.U16(channel_id);
  const std::size_t array = w.BeginLength32();
  for (const auto& [log_time, offset] : entries) {
    w.U64(log_time);
    w.U64(offset);
  }
  w.EndLength32(array);
  w.EndRecord(at);
}

core::Result<RawRecord> NextRecord(std::span<const std::uint8_t> bytes, std::size_t pos, std::uint64_t base,
                                   std::string_view where) {
  const std::uint64_t offset = base + pos;
  const std::size_t left = bytes.size() - pos;
  if (left < mcap::kRecordPrefixSize) {
    return FormatError(StrCat("truncated: ", where, " ends at offset ", At(base + bytes.size()),
                              " inside the record prefix that starts at offset ", At(offset), " (", std::to_string(left),
                              " of 9 bytes)"));
  }
  RawRecord r;
  r.opcode = bytes[pos];
  r.offset = offset;
  std::uint64_t length = 0;
  for (int i = 0; i < 8; ++i) length |= std::uint64_t{bytes[pos + 1 + static_cast<std::size_t>(i)]} << (8 * i);
  if (length > left - mcap::kRecordPrefixSize) {
    return FormatError(StrCat("truncated: ", mcap::OpcodeName(r.opcode), " record at offset ", At(offset),
                              " declares ", std::to_string(length), " bytes of content but ", where, " has only ",
                              std::to_string(left - mcap::kRecordPrefixSize), " left"));
  }
  r.content = bytes.subspan(pos + mcap::kRecordPrefixSize, static_cast<std::size_t>(length));
  return r;
}

core::Result<mcap::Header> ParseHeader(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::Header h;
  h.profile = in.String("profile");
  h.library = in.String("library");
  return Finish(in, std::move(h));
}

core::Result<mcap::Footer> ParseFooter(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::Footer f;
  f.summary_start = in.U64("summary_start");
  f.summary_offset_start = in.U64("summary_offset_start");
  f.summary_crc = in.U32("summary_crc");
  return Finish(in, f);
}

core::Result<mcap::Schema> ParseSchema(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::Schema s;
  s.offset = r.offset;
  s.id = in.U16("id");
  s.name = in.String("name");
  s.encoding = in.String("encoding");
  s.data = in.String("data");
  if (in.ok() && s.id == 0) in.Fail(StrCat(in.context().Describe(), ": schema id 0 is reserved (it means \"no schema\")"));
  return Finish(in, std::move(s));
}

core::Result<mcap::Channel> ParseChannel(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::Channel c;
  c.offset = r.offset;
  c.id = in.U16("id");
  c.schema_id = in.U16("schema_id");
  c.topic = in.String("topic");
  c.message_encoding = in.String("message_encoding");
  c.metadata = in.StringMap("metadata");
  return Finish(in, std::move(c));
}

core::Result<mcap::MessageView> ParseMessage(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::MessageView m;
  m.offset = r.offset;
  m.channel_id = in.U16("channel_id");
  m.sequence = in.U32("sequence");
  m.log_time = in.U64("log_time");
  m.publish_time = in.U64("publish_time");
  m.data = in.Rest();
  return Finish(in, m);
}

core::Result<mcap::ChunkIndex> ParseChunkIndex(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::ChunkIndex c;
  c.message_start_time = in.U64("message_start_time");
  c.message_end_time = in.U64("message_end_time");
  c.chunk_start_offset = in.U64("chunk_start_offset");
  c.chunk_length = in.U64("chunk_length");
  c.message_index_offsets = in.U16U64Map("message_index_offsets");
  c.message_index_length = in.U64("message_index_length");
  c.compression = in.String("compression");
  c.compressed_size = in.U64("compressed_size");
  c.uncompressed_size = in.U64("uncompressed_size");
  return Finish(in, std::move(c));
}

core::Result<mcap::Statistics> ParseStatistics(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::Statistics s;
  s.message_count = in.U64("message_count");
  s.schema_count = in.U16("schema_count");
  s.channel_count = in.U32("channel_count");
  s.attachment_count = in.U32("attachment_count");
  s.metadata_count = in.U32("metadata_count");
  s.chunk_count = in.U32("chunk_count");
  s.message_start_time = in.U64("message_start_time");
  s.message_end_time = in.U64("message_end_time");
  s.channel_message_counts = in.U16U64Map("channel_message_counts");
  return Finish(in, std::move(s));
}

core::Result<mcap::Metadata> ParseMetadata(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::Metadata m;
  m.name = in.String("name");
  m.metadata = in.StringMap("metadata");
  return Finish(in, std::move(m));
}

core::Result<mcap::MetadataIndex> ParseMetadataIndex(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::MetadataIndex m;
  m.offset = in.U64("offset");
  m.length = in.U64("length");
  m.name = in.String("name");
  return Finish(in, std::move(m));
}

core::Result<mcap::SummaryOffset> ParseSummaryOffset(const RawRecord& r) {
  ByteReader in = Fields(r);
  mcap::SummaryOffset s;
  s.group_opcode = in.U8("group_opcode");
  s.group_start = in.U64("group_start");
  s.group_length = in.U64("group_length");
  return Finish(in, s);
}

core::Result<std::uint32_t> ParseDataEnd(const RawRecord& r) {
  ByteReader in = Fields(r);
  const std::uint32_t crc = in.U32("data_section_crc");
  return Finish(in, crc);
}

core::Result<ChunkView> ParseChunk(const RawRecord& r) {
  ByteReader in = Fields(r);
  ChunkView c;
  c.message_start_time = in.U64("message_start_time");
  c.message_end_time = in.U64("message_end_time");
  c.uncompressed_size = in.U64("uncompressed_size");
  c.uncompressed_crc = in.U32("uncompressed_crc");
  c.compression = in.String("compression");
  const std::uint64_t length = in.U64("records length");
  c.records_offset = in.offset();
  c.records = in.Bytes(length, "records");
  return Finish(in, std::move(c));
}

core::Result<MessageIndexView> ParseMessageIndex(const RawRecord& r) {
  ByteReader in = Fields(r);
  MessageIndexView m;
  m.channel_id = in.U16("channel_id");
  ByteReader array = in.Sub32("records");
  if (in.ok() && array.remaining() % 16 != 0) {
    in.Fail(StrCat(in.context().Describe(), ": records array of ", std::to_string(array.remaining()),
                   " bytes is not a whole number of (log_time, offset) pairs"));
  }
  while (in.ok() && array.ok() && array.remaining() > 0) {
    const std::uint64_t log_time = array.U64("log_time");
    const std::uint64_t offset = array.U64("offset");
    m.entries.emplace_back(log_time, offset);
  }
  if (!array.ok()) in.Fail(array.error());
  return Finish(in, std::move(m));
}

}  // namespace framegraph::recording::internal
