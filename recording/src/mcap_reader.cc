#include "framegraph/recording/mcap_reader.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "framegraph/recording/crc32.h"
#include "mcap_records.h"

namespace framegraph::recording {

using core::StrCat;
using internal::FormatError;
using internal::RawRecord;

namespace {

constexpr std::uint8_t Op(mcap::Opcode op) { return static_cast<std::uint8_t>(op); }
std::string At(std::uint64_t offset) { return std::to_string(offset); }
std::string Hex(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

bool Same(const mcap::Schema& a, const mcap::Schema& b) {
  return a.id == b.id && a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}
bool Same(const mcap::Channel& a, const mcap::Channel& b) {
  return a.id == b.id && a.schema_id == b.schema_id && a.topic == b.topic && a.message_encoding == b.message_encoding &&
         a.metadata == b.metadata;
}

/// Records MCAP reserves for the future (0x10-0x7F) or leaves to applications (0x80-0xFF):
/// readers skip them.
bool IsUnknownOpcode(std::uint8_t op) { return op == 0 || op > Op(mcap::Opcode::kDataEnd); }

/// The definitions met so far while reading the data section, to check each use against.
struct Definitions {
  std::map<std::uint16_t, mcap::Schema> schemas;
  std::map<std::uint16_t, mcap::Channel> channels;
};

}  // namespace

core::Result<McapReader> McapReader::Open(std::span<const std::uint8_t> bytes) {
  McapReader reader(bytes);
  const std::size_t size = bytes.size();
  if (size < mcap::kMagic.size()) {
    return FormatError(StrCat("truncated: the file is ", std::to_string(size),
                              " bytes, shorter than the 8-byte MCAP magic at offset 0"));
  }
  if (!std::equal(mcap::kMagic.begin(), mcap::kMagic.end(), bytes.begin())) {
    if (std::equal(mcap::kMagic.begin(), mcap::kMagic.begin() + 5, bytes.begin())) {
      return FormatError(StrCat("unsupported MCAP major version byte 0x", Hex(bytes[5]).substr(8),
                                " at offset 5 (this reader knows version '0')"));
    }
    return FormatError("not an MCAP file: bad magic at offset 0 (expected 89 4d 43 41 50 30 0d 0a)");
  }
  core::Result<RawRecord> header = internal::NextRecord(bytes, mcap::kMagic.size(), 0, "the file");
  if (!header) return header.error();
  if (header->opcode != Op(mcap::Opcode::kHeader)) {
    return FormatError(StrCat("expected a Header record at offset 8, found ", mcap::OpcodeName(header->opcode)));
  }
  core::Result<mcap::Header> parsed = internal::ParseHeader(*header);
  if (!parsed) return parsed.error();
  reader.header_ = std::move(*parsed);
  reader.data_start_ = header->offset + header->size();

  // The end: Footer (fixed size) and the trailing magic.
  const std::uint64_t tail = mcap::kRecordPrefixSize + mcap::kFooterContentSize + mcap::kMagic.size();
  if (size < reader.data_start_ + tail ||
      !std::equal(mcap::kMagic.begin(), mcap::kMagic.end(), bytes.end() - static_cast<std::ptrdiff_t>(mcap::kMagic.size()))) {
    return FormatError(StrCat("truncated: no MCAP magic at the end of the file (offset ",
                              At(size >= 8 ? size - 8 : 0), "; the file is ", std::to_string(size),
                              " bytes): it was cut short, or the recording was not closed"));
  }
  reader.footer_offset_ = size - tail;
  core::Result<RawRecord> footer = internal::NextRecord(bytes, reader.footer_offset_, 0, "the file");
  if (!footer) return footer.error();
  if (footer->opcode != Op(mcap::Opcode::kFooter) || footer->content.size() != mcap::kFooterContentSize) {
    return FormatError(StrCat("expected a Footer record of 20 bytes at offset ", At(reader.footer_offset_), ", found ",
                              mcap::OpcodeName(footer->opcode), " of ", std::to_string(footer->content.size())));
  }
  core::Result<mcap::Footer> parsed_footer = internal::ParseFooter(*footer);
  if (!parsed_footer) return parsed_footer.error();
  reader.footer_ = *parsed_footer;
  if (core::Status s = reader.ReadSummary(); !s) return s.error();
  return reader;
}

core::Status McapReader::ReadSummary() {
  const mcap::Footer& f = footer_;
  const std::uint64_t end = footer_offset_;
  if (f.summary_start != 0 && (f.summary_start < data_start_ || f.summary_start > end)) {
    return FormatError(StrCat("Footer at offset ", At(end), ": summary_start ", At(f.summary_start),
                              " is outside the file's data (", At(data_start_), " to ", At(end), ")"));
  }
  if (f.summary_offset_start != 0 &&
      (f.summary_offset_start < std::max(f.summary_start, data_start_) || f.summary_offset_start > end)) {
    return FormatError(StrCat("Footer at offset ", At(end), ": summary_offset_start ", At(f.summary_offset_start),
                              " is outside the summary (", At(f.summary_start), " to ", At(end), ")"));
  }
  const std::uint64_t begin = f.summary_start != 0 ? f.summary_start : (f.summary_offset_start != 0 ? f.summary_offset_start : end);
  if (f.summary_crc != 0) {
    Crc32 crc;
    crc.Update(bytes_.subspan(static_cast<std::size_t>(begin), static_cast<std::size_t>(end - begin)));
    // ...and the Footer's own opcode, length, summary_start and summary_offset_start.
    crc.Update(bytes_.subspan(static_cast<std::size_t>(end), 1 + 8 + 8 + 8));
    if (crc.value() != f.summary_crc) {
      return FormatError(StrCat("summary CRC mismatch: the summary from offset ", At(begin), " to the Footer at offset ",
                                At(end), " hashes to ", Hex(crc.value()), " but the Footer records ",
                                Hex(f.summary_crc)));
    }
  }
  if (f.summary_start == 0) return core::Ok{};
  summary_.present = true;
  const auto region = bytes_.subspan(static_cast<std::size_t>(begin), static_cast<std::size_t>(end - begin));
  std::size_t pos = 0;
  while (pos < region.size()) {
    core::Result<RawRecord> r = internal::NextRecord(region, pos, begin, "the summary section");
    if (!r) return r.error();
    pos += static_cast<std::size_t>(r->size());
    switch (static_cast<mcap::Opcode>(r->opcode)) {
      case mcap::Opcode::kSchema: {
        core::Result<mcap::Schema> s = internal::ParseSchema(*r);
        if (!s) return s.error();
        summary_.schemas[s->id] = std::move(*s);
        break;
      }
      case mcap::Opcode::kChannel: {
        core::Result<mcap::Channel> c = internal::ParseChannel(*r);
        if (!c) return c.error();
        summary_.channels[c->id] = std::move(*c);
        break;
      }
      case mcap::Opcode::kChunkIndex: {
        core::Result<mcap::ChunkIndex> c = internal::ParseChunkIndex(*r);
        if (!c) return c.error();
        summary_.chunk_indexes.push_back(std::move(*c));
        break;
      }
      case mcap::Opcode::kStatistics: {
        if (summary_.statistics) {
          return FormatError(StrCat("a second Statistics record at offset ", At(r->offset), " (a file has at most one)"));
        }
        core::Result<mcap::Statistics> s = internal::ParseStatistics(*r);
        if (!s) return s.error();
        summary_.statistics = std::move(*s);
        break;
      }
      case mcap::Opcode::kMetadataIndex: {
        core::Result<mcap::MetadataIndex> m = internal::ParseMetadataIndex(*r);
        if (!m) return m.error();
        summary_.metadata_indexes.push_back(std::move(*m));
        break;
      }
      case mcap::Opcode::kAttachmentIndex:
      case mcap::Opcode::kSummaryOffset:
        break;  // attachments are not read; summary offsets only speed up partial reads
      default:
        if (IsUnknownOpcode(r->opcode)) break;
        return FormatError(StrCat(mcap::OpcodeName(r->opcode), " record at offset ", At(r->offset),
                                  " is not allowed in the summary section"));
    }
  }
  return core::Ok{};
}

namespace {

/// Checks a definition (Schema or Channel) against an earlier one with the same id and against
/// the summary's copy: MCAP requires every record of one id to be identical. `kind` is "Schema" or
/// "Channel", `noun` "schema" or "channel".
template <typename Record>
core::Status CheckDefinition(const Record& r, const char* kind, const char* noun, std::map<std::uint16_t, Record>& seen,
                             const std::map<std::uint16_t, Record>& summary) {
  auto [it, inserted] = seen.emplace(r.id, r);
  if (!inserted && !Same(it->second, r)) {
    return FormatError(StrCat(kind, " record at offset ", At(r.offset), " redefines ", noun, " id ", std::to_string(r.id),
                              " differently from the one at offset ", At(it->second.offset)));
  }
  const auto in_summary = summary.find(r.id);
  if (in_summary != summary.end() && !Same(in_summary->second, r)) {
    return FormatError(StrCat(kind, " record at offset ", At(r.offset), " differs from the summary's ", noun, " ",
                              std::to_string(r.id), " at offset ", At(in_summary->second.offset)));
  }
  return core::Ok{};
}

core::Status CheckSchema(const mcap::Schema& s, Definitions& defs, const McapSummary& summary) {
  return CheckDefinition(s, "Schema", "schema", defs.schemas, summary.schemas);
}

core::Status CheckChannel(const mcap::Channel& c, Definitions& defs, const McapSummary& summary) {
  if (c.schema_id != 0 && defs.schemas.find(c.schema_id) == defs.schemas.end()) {
    return FormatError(StrCat("Channel record at offset ", At(c.offset), " (", c.topic, ") refers to schema id ",
                              std::to_string(c.schema_id), ", which no Schema record before it defines"));
  }
  return CheckDefinition(c, "Channel", "channel", defs.channels, summary.channels);
}

core::Status CheckMessage(const mcap::MessageView& m, const Definitions& defs) {
  if (defs.channels.find(m.channel_id) == defs.channels.end()) {
    return FormatError(StrCat("Message record at offset ", At(m.offset), " is on channel id ", std::to_string(m.channel_id),
                              ", which no Channel record before it defines"));
  }
  return core::Ok{};
}

/// Checks a Chunk (uncompressed, sizes, CRC) and returns its fields.
core::Result<internal::ChunkView> OpenChunk(const RawRecord& r) {
  core::Result<internal::ChunkView> chunk = internal::ParseChunk(r);
  if (!chunk) return chunk.error();
  if (!chunk->compression.empty()) {
    return FormatError(StrCat("Chunk record at offset ", At(r.offset), " is compressed with '", chunk->compression,
                              "', which this reader does not support (framegraph writes uncompressed chunks)"));
  }
  if (chunk->uncompressed_size != chunk->records.size()) {
    return FormatError(StrCat("Chunk record at offset ", At(r.offset), ": uncompressed_size ",
                              std::to_string(chunk->uncompressed_size), " differs from its ",
                              std::to_string(chunk->records.size()), " bytes of records"));
  }
  if (chunk->uncompressed_crc != 0) {
    const std::uint32_t crc = ComputeCrc32(chunk->records);
    if (crc != chunk->uncompressed_crc) {
      return FormatError(StrCat("CRC mismatch in the Chunk record at offset ", At(r.offset), ": its records (offset ",
                                At(chunk->records_offset), ", ", std::to_string(chunk->records.size()),
                                " bytes) hash to ", Hex(crc), " but the chunk records ", Hex(chunk->uncompressed_crc)));
    }
  }
  return chunk;
}

}  // namespace

core::Status McapReader::ReadAll(const Visitor& visitor) const {
  Definitions defs;
  auto on_schema = [&](const mcap::Schema& s) -> core::Status {
    if (core::Status st = CheckSchema(s, defs, summary_); !st) return st;
    return visitor.on_schema ? visitor.on_schema(s) : core::Status(core::Ok{});
  };
  auto on_channel = [&](const mcap::Channel& c) -> core::Status {
    if (core::Status st = CheckChannel(c, defs, summary_); !st) return st;
    return visitor.on_channel ? visitor.on_channel(c) : core::Status(core::Ok{});
  };
  auto on_message = [&](const mcap::MessageView& m) -> core::Status {
    if (core::Status st = CheckMessage(m, defs); !st) return st;
    return visitor.on_message ? visitor.on_message(m) : core::Status(core::Ok{});
  };
  // The data section runs up to the summary when there is one, else up to the Footer.
  const std::uint64_t limit = footer_.summary_start != 0 ? footer_.summary_start
                              : footer_.summary_offset_start != 0 ? footer_.summary_offset_start
                                                                   : footer_offset_;
  const auto data = bytes_.first(static_cast<std::size_t>(limit));
  std::size_t pos = static_cast<std::size_t>(data_start_);
  for (;;) {
    if (pos >= data.size()) {
      return FormatError(StrCat("truncated: the data section ends at offset ", At(data.size()),
                                " without a Data End record"));
    }
    core::Result<RawRecord> r = internal::NextRecord(data, pos, 0, "the data section");
    if (!r) return r.error();
    pos += static_cast<std::size_t>(r->size());
    switch (static_cast<mcap::Opcode>(r->opcode)) {
      case mcap::Opcode::kSchema: {
        core::Result<mcap::Schema> s = internal::ParseSchema(*r);
        if (!s) return s.error();
        if (core::Status st = on_schema(*s); !st) return st;
        break;
      }
      case mcap::Opcode::kChannel: {
        core::Result<mcap::Channel> c = internal::ParseChannel(*r);
        if (!c) return c.error();
        if (core::Status st = on_channel(*c); !st) return st;
        break;
      }
      case mcap::Opcode::kMessage: {
        core::Result<mcap::MessageView> m = internal::ParseMessage(*r);
        if (!m) return m.error();
        if (core::Status st = on_message(*m); !st) return st;
        break;
      }
      case mcap::Opcode::kChunk: {
        core::Result<internal::ChunkView> chunk = OpenChunk(*r);
        if (!chunk) return chunk.error();
        const std::string where = StrCat("the Chunk record at offset ", At(r->offset));
        std::size_t inner = 0;
        while (inner < chunk->records.size()) {
          core::Result<RawRecord> c = internal::NextRecord(chunk->records, inner, chunk->records_offset, where);
          if (!c) return c.error();
          inner += static_cast<std::size_t>(c->size());
          core::Status st = core::Ok{};
          if (c->opcode == Op(mcap::Opcode::kSchema)) {
            core::Result<mcap::Schema> s = internal::ParseSchema(*c);
            st = s ? on_schema(*s) : core::Status(s.error());
          } else if (c->opcode == Op(mcap::Opcode::kChannel)) {
            core::Result<mcap::Channel> ch = internal::ParseChannel(*c);
            st = ch ? on_channel(*ch) : core::Status(ch.error());
          } else if (c->opcode == Op(mcap::Opcode::kMessage)) {
            core::Result<mcap::MessageView> m = internal::ParseMessage(*c);
            st = m ? on_message(*m) : core::Status(m.error());
          } else if (!IsUnknownOpcode(c->opcode)) {
            st = FormatError(StrCat(mcap::OpcodeName(c->opcode), " record at offset ", At(c->offset),
                                    " is not allowed inside a chunk"));
          }
          if (!st) return st;
        }
        break;
      }
      case mcap::Opcode::kMetadata: {
        core::Result<mcap::Metadata> m = internal::ParseMetadata(*r);
        if (!m) return m.error();
        if (visitor.on_metadata) {
          if (core::Status st = visitor.on_metadata(*m); !st) return st;
        }
        break;
      }
      case mcap::Opcode::kMessageIndex:
      case mcap::Opcode::kAttachment:
        break;  // indexes are for ReadIndexed; attachments are not read
      case mcap::Opcode::kDataEnd: {
        core::Result<std::uint32_t> recorded = internal::ParseDataEnd(*r);
        if (!recorded) return recorded.error();
        if (*recorded != 0) {
          const std::uint32_t crc = ComputeCrc32(bytes_.first(static_cast<std::size_t>(r->offset)));
          if (crc != *recorded) {
            return FormatError(StrCat("data section CRC mismatch: bytes 0 to ", At(r->offset), " hash to ", Hex(crc),
                                      " but the Data End record at offset ", At(r->offset), " records ",
                                      Hex(*recorded)));
          }
        }
        return core::Ok{};
      }
      default:
        if (IsUnknownOpcode(r->opcode)) break;
        return FormatError(StrCat(mcap::OpcodeName(r->opcode), " record at offset ", At(r->offset),
                                  " is not allowed in the data section"));
    }
  }
}

core::Status McapReader::ReadIndexed(const IndexedQuery& query,
                                     const std::function<core::Status(const mcap::MessageView&)>& on_message) const {
  if (!summary_.present) {
    return FormatError("the file has no summary section, so no chunk index to seek with (read it from the start)");
  }
  const std::uint64_t limit = footer_.summary_start;  // chunks live in the data section
  for (const mcap::ChunkIndex& index : summary_.chunk_indexes) {
    if (index.message_end_time < query.start_time || index.message_start_time > query.end_time) continue;
    const std::string what = StrCat("the Chunk Index for the chunk at offset ", At(index.chunk_start_offset));
    if (index.chunk_start_offset < data_start_ || index.chunk_start_offset >= limit ||
        index.chunk_length > limit - index.chunk_start_offset) {
      return FormatError(StrCat(what, " points outside the data section (", At(data_start_), " to ", At(limit), ")"));
    }
    const auto span = bytes_.subspan(static_cast<std::size_t>(index.chunk_start_offset),
                                     static_cast<std::size_t>(index.chunk_length));
    core::Result<RawRecord> r = internal::NextRecord(span, 0, index.chunk_start_offset, what);
    if (!r) return r.error();
    if (r->opcode != Op(mcap::Opcode::kChunk) || r->size() != index.chunk_length) {
      return FormatError(StrCat(what, ": the record there is ", mcap::OpcodeName(r->opcode), " of ",
                                std::to_string(r->size()), " bytes, not a Chunk of ", std::to_string(index.chunk_length)));
    }
    core::Result<internal::ChunkView> chunk = OpenChunk(*r);
    if (!chunk) return chunk.error();

    // Every selected channel's message index, merged into file order.
    std::vector<std::pair<std::uint64_t, std::uint64_t>> selected;  // (offset in chunk, log time)
    for (const auto& [channel_id, mi_offset] : index.message_index_offsets) {
      if (!query.channels.empty() && query.channels.count(channel_id) == 0) continue;
      if (mi_offset < data_start_ || mi_offset >= limit) {
        return FormatError(StrCat(what, ": the message index of channel ", std::to_string(channel_id), " at offset ",
                                  At(mi_offset), " is outside the data section"));
      }
      core::Result<RawRecord> mr = internal::NextRecord(bytes_.first(static_cast<std::size_t>(limit)),
                                                        static_cast<std::size_t>(mi_offset), 0, "the data section");
      if (!mr) return mr.error();
      if (mr->opcode != Op(mcap::Opcode::kMessageIndex)) {
        return FormatError(StrCat(what, " says channel ", std::to_string(channel_id), "'s message index is at offset ",
                                  At(mi_offset), ", but a ", mcap::OpcodeName(mr->opcode), " record is there"));
      }
      core::Result<internal::MessageIndexView> mi = internal::ParseMessageIndex(*mr);
      if (!mi) return mi.error();
      if (mi->channel_id != channel_id) {
        return FormatError(StrCat("Message Index record at offset ", At(mi_offset), " is for channel ",
                                  std::to_string(mi->channel_id), ", but its chunk index says channel ",
                                  std::to_string(channel_id)));
      }
      for (const auto& [log_time, offset] : mi->entries) {
        if (log_time >= query.start_time && log_time <= query.end_time) selected.emplace_back(offset, log_time);
      }
    }
    std::sort(selected.begin(), selected.end());
    for (const auto& [offset, log_time] : selected) {
      if (offset >= chunk->records.size()) {
        return FormatError(StrCat("a message index entry points at offset ", At(offset), " in the Chunk at offset ",
                                  At(r->offset), ", past its ", std::to_string(chunk->records.size()),
                                  " bytes of records"));
      }
      const std::string where = StrCat("the Chunk record at offset ", At(r->offset));
      core::Result<RawRecord> mr =
          internal::NextRecord(chunk->records, static_cast<std::size_t>(offset), chunk->records_offset, where);
      if (!mr) return mr.error();
      if (mr->opcode != Op(mcap::Opcode::kMessage)) {
        return FormatError(StrCat("a message index entry points at offset ", At(mr->offset), ", where a ",
                                  mcap::OpcodeName(mr->opcode), " record is, not a Message"));
      }
      core::Result<mcap::MessageView> m = internal::ParseMessage(*mr);
      if (!m) return m.error();
      if (m->log_time != log_time || (!query.channels.empty() && query.channels.count(m->channel_id) == 0) ||
          summary_.channels.find(m->channel_id) == summary_.channels.end()) {
        return FormatError(StrCat("Message record at offset ", At(m->offset), " (channel ", std::to_string(m->channel_id),
                                  ", log time ", std::to_string(m->log_time),
                                  ") does not match its message index entry or any summary channel"));
      }
      if (core::Status st = on_message(*m); !st) return st;
    }
  }
  return core::Ok{};
}

core::Result<mcap::Metadata> McapReader::ReadMetadata(const mcap::MetadataIndex& index) const {
  if (index.offset < data_start_ || index.offset >= bytes_.size() || index.length > bytes_.size() - index.offset) {
    return FormatError(StrCat("the Metadata Index for '", index.name, "' points at offset ", At(index.offset),
                              ", outside the file"));
  }
  core::Result<RawRecord> r = internal::NextRecord(
      bytes_.subspan(static_cast<std::size_t>(index.offset), static_cast<std::size_t>(index.length)), 0, index.offset,
      "the metadata record");
  if (!r) return r.error();
  if (r->opcode != Op(mcap::Opcode::kMetadata)) {
    return FormatError(StrCat("the Metadata Index for '", index.name, "' points at offset ", At(index.offset), ", where a ",
                              mcap::OpcodeName(r->opcode), " record is"));
  }
  return internal::ParseMetadata(*r);
}

}  // namespace framegraph::recording
