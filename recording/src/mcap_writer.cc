#include "framegraph/recording/mcap_writer.h"

#include <limits>
#include <stdexcept>

#include "byte_io.h"
#include "mcap_records.h"

namespace framegraph::recording {

using internal::ByteWriter;

namespace {

constexpr std::uint8_t Op(mcap::Opcode op) { return static_cast<std::uint8_t>(op); }

void RequireU32(std::size_t size, const char* what) {
  if (size > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument(std::string(what) + " is longer than 4 GiB, which MCAP cannot hold");
  }
}

}  // namespace

McapWriter::McapWriter(std::unique_ptr<OutputSink> sink, McapWriterOptions options)
    : sink_(std::move(sink)), options_(std::move(options)) {}

McapWriter::~McapWriter() = default;

core::Result<std::unique_ptr<McapWriter>> McapWriter::Create(std::unique_ptr<OutputSink> sink,
                                                             McapWriterOptions options) {
  if (sink == nullptr) return core::InvalidArgument("McapWriter: no output");
  if (options.chunk_size == 0) return core::InvalidArgument("McapWriter: chunk_size must be > 0");
  std::unique_ptr<McapWriter> writer(new McapWriter(std::move(sink), std::move(options)));
  std::vector<std::uint8_t> bytes(mcap::kMagic.begin(), mcap::kMagic.end());
  ByteWriter w(bytes);
  internal::WriteHeader(w, mcap::Header{writer->options_.profile, writer->options_.library});
  if (core::Status s = writer->Emit(bytes); !s) return s.error();
  return writer;
}

std::uint16_t McapWriter::AddSchema(std::string name, std::string encoding, std::string data) {
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::invalid_argument("McapWriter: more than 65535 schemas");
  }
  RequireU32(data.size(), "schema data");
  mcap::Schema s;
  s.id = static_cast<std::uint16_t>(schemas_.size() + 1);
  s.name = std::move(name);
  s.encoding = std::move(encoding);
  s.data = std::move(data);
  schemas_.push_back(std::move(s));
  schema_written_.push_back(false);
  statistics_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                                     mcap::KeyValues metadata) {
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("McapWriter: channel " + topic + " names unknown schema id " + std::to_string(schema_id));
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw std::invalid_argument("McapWriter: more than 65535 channels");
  }
  mcap::Channel c;
  c.id = static_cast<std::uint16_t>(channels_.size() + 1);
  c.schema_id = schema_id;
  c.topic = std::move(topic);
  c.message_encoding = std::move(message_encoding);
  c.metadata = std::move(metadata);
  channels_.push_back(std::move(c));
  channel_written_.push_back(false);
  statistics_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

void McapWriter::AddMetadata(std::string name, mcap::KeyValues metadata) {
  metadata_.push_back(mcap::Metadata{std::move(name), std::move(metadata)});
}

core::Status McapWriter::Emit(std::span<const std::uint8_t> bytes) {
  if (failed_) return *failed_;
  if (core::Status s = sink_->Write(bytes); !s) {
    failed_ = s.error();
    return s;
  }
  if (in_data_section_) data_crc_.Update(bytes);
  offset_ += bytes.size();
  return core::Ok{};
}

core::Status McapWriter::Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                               std::uint64_t publish_time, std::span<const std::uint8_t> data) {
  return Append(channel_id, sequence, log_time, publish_time, data, std::nullopt);
}

core::Status McapWriter::WriteLatched(std::uint16_t channel_id, std::uint64_t key, std::uint32_t sequence,
                                      std::uint64_t log_time, std::uint64_t publish_time,
                                      std::span<const std::uint8_t> data) {
  return Append(channel_id, sequence, log_time, publish_time, data, key);
}

core::Status McapWriter::Append(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                                std::uint64_t publish_time, std::span<const std::uint8_t> data,
                                std::optional<std::uint64_t> latched_key) {
  if (failed_) return *failed_;
  if (closed_) return core::InvalidArgument("McapWriter: write after Close()");
  if (channel_id == 0 || channel_id > channels_.size()) {
    return core::InvalidArgument("McapWriter: unknown channel id " + std::to_string(channel_id));
  }
  if (!chunk_.empty()) {
    const bool full = chunk_.size() >= options_.chunk_size;
    const bool old = log_time > chunk_start_ && log_time - chunk_start_ >= options_.chunk_duration_ns;
    if (full || old) {
      if (core::Status s = CloseChunk(); !s) return s;
    }
  }
  if (chunk_.empty()) {
    // A new chunk starts with the remembered latched messages (class comment), except the one
    // this message is about to replace.
    for (const auto& [id, m] : latched_) {
      if (latched_key && id.first == channel_id && id.second == *latched_key) continue;
      AddToChunk(id.first, m.sequence, log_time, m.publish_time, m.data);
    }
  }
  AddToChunk(channel_id, sequence, log_time, publish_time, data);
  if (latched_key) Remember(channel_id, *latched_key, sequence, publish_time, data);
  return core::Ok{};
}

void McapWriter::AddToChunk(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                            std::uint64_t publish_time, std::span<const std::uint8_t> data) {
  ByteWriter w(chunk_);
  const std::size_t c = channel_id - 1u;
  if (!channel_written_[c]) {
    // The channel (and its schema) go into the chunk of its first message, before it: a reader
    // scanning from the start meets every definition before its use.
    const std::uint16_t schema_id = channels_[c].schema_id;
    if (schema_id != 0 && !schema_written_[schema_id - 1u]) {
      internal::WriteSchema(w, schemas_[schema_id - 1u]);
      schema_written_[schema_id - 1u] = true;
    }
    internal::WriteChannel(w, channels_[c]);
    channel_written_[c] = true;
  }
  if (chunk_index_entries_.empty()) {
    chunk_start_ = log_time;
    chunk_end_ = log_time;
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  chunk_index_entries_[channel_id].emplace_back(log_time, chunk_.size());
  internal::WriteMessage(w, channel_id, sequence, log_time, publish_time, data);

  if (statistics_.message_count == 0) {
    statistics_.message_start_time = log_time;
    statistics_.message_end_time = log_time;
  }
  statistics_.message_start_time = std::min(statistics_.message_start_time, log_time);
  statistics_.message_end_time = std::max(statistics_.message_end_time, log_time);
  ++statistics_.message_count;
  ++statistics_.channel_message_counts[channel_id];
}

void McapWriter::Remember(std::uint16_t channel_id, std::uint64_t key, std::uint32_t sequence,
                          std::uint64_t publish_time, std::span<const std::uint8_t> data) {
  const auto id = std::make_pair(channel_id, key);
  auto it = latched_.find(id);
  if (it == latched_.end()) {
    if (latched_.size() >= options_.max_latched_messages || latched_bytes_ + data.size() > options_.max_latched_bytes) {
      ++latched_dropped_;
      return;
    }
    it = latched_.emplace(id, Latched{}).first;
  } else if (latched_bytes_ - it->second.data.size() + data.size() > options_.max_latched_bytes) {
    // Replacing it would exceed the byte bound: forget this key rather than keep a stale copy.
    latched_bytes_ -= it->second.data.size();
    latched_.erase(it);
    ++latched_dropped_;
    return;
  }
  latched_bytes_ = latched_bytes_ - it->second.data.size() + data.size();
  it->second.sequence = sequence;
  it->second.publish_time = publish_time;
  it->second.data.assign(data.begin(), data.end());
}

std::optional<std::uint64_t> McapWriter::open_chunk_start() const {
  if (chunk_.empty()) return std::nullopt;
  return chunk_start_;
}

core::Status McapWriter::CloseChunk() {
  if (failed_) return *failed_;
  if (chunk_.empty()) return core::Ok{};
  mcap::ChunkIndex index;
  index.message_start_time = chunk_start_;
  index.message_end_time = chunk_end_;
  index.chunk_start_offset = offset_;
  index.compression = "";
  index.compressed_size = chunk_.size();
  index.uncompressed_size = chunk_.size();

  // The Chunk record: its fixed fields, then the records field written straight from chunk_.
  std::vector<std::uint8_t> head;
  ByteWriter w(head);
  w.U8(Op(mcap::Opcode::kChunk));
  const std::uint64_t fields = 8 + 8 + 8 + 4 + 4 + 8;  // times, size, crc, "" compression, records length
  w.U64(fields + chunk_.size());
  w.U64(chunk_start_);
  w.U64(chunk_end_);
  w.U64(chunk_.size());
  w.U32(ComputeCrc32(chunk_));
  w.String("");
  w.U64(chunk_.size());
  index.chunk_length = head.size() + chunk_.size();
  if (core::Status s = Emit(head); !s) return s;
  if (core::Status s = Emit(chunk_); !s) return s;

  std::vector<std::uint8_t> indexes;
  ByteWriter iw(indexes);
  for (const auto& [channel_id, entries] : chunk_index_entries_) {
    index.message_index_offsets[channel_id] = offset_ + indexes.size();
    internal::WriteMessageIndex(iw, channel_id, entries);
  }
  index.message_index_length = indexes.size();
  if (core::Status s = Emit(indexes); !s) return s;

  chunk_indexes_.push_back(std::move(index));
  ++statistics_.chunk_count;
  chunk_.clear();
  chunk_index_entries_.clear();
  return core::Ok{};
}

core::Status McapWriter::Close() {
  if (closed_) return failed_ ? core::Status(*failed_) : core::Status(core::Ok{});
  closed_ = true;
  if (core::Status s = CloseChunk(); !s) return s;

  // Data section tail: the metadata records, then Data End with the CRC of all bytes before it.
  std::vector<std::uint8_t> tail;
  ByteWriter tw(tail);
  std::vector<mcap::MetadataIndex> metadata_indexes;
  for (const mcap::Metadata& m : metadata_) {
    const std::size_t start = tail.size();
    internal::WriteMetadata(tw, m);
    metadata_indexes.push_back(mcap::MetadataIndex{offset_ + start, tail.size() - start, m.name});
  }
  statistics_.metadata_count = static_cast<std::uint32_t>(metadata_.size());
  if (core::Status s = Emit(tail); !s) return s;
  std::vector<std::uint8_t> data_end;
  ByteWriter dw(data_end);
  internal::WriteDataEnd(dw, data_crc_.value());
  in_data_section_ = false;
  if (core::Status s = Emit(data_end); !s) return s;

  // Summary: each group once, grouped by opcode, with a Summary Offset per group.
  const std::uint64_t summary_start = offset_;
  std::vector<std::uint8_t> summary;
  ByteWriter sw(summary);
  std::vector<mcap::SummaryOffset> groups;
  auto group = [&](mcap::Opcode op, auto&& write_all) {
    const std::size_t start = summary.size();
    write_all();
    if (summary.size() > start) groups.push_back(mcap::SummaryOffset{Op(op), summary_start + start, summary.size() - start});
  };
  group(mcap::Opcode::kSchema, [&] {
    for (const mcap::Schema& s : schemas_) internal::WriteSchema(sw, s);
  });
  group(mcap::Opcode::kChannel, [&] {
    for (const mcap::Channel& c : channels_) internal::WriteChannel(sw, c);
  });
  group(mcap::Opcode::kStatistics, [&] { internal::WriteStatistics(sw, statistics_); });
  group(mcap::Opcode::kChunkIndex, [&] {
    for (const mcap::ChunkIndex& c : chunk_indexes_) internal::WriteChunkIndex(sw, c);
  });
  group(mcap::Opcode::kMetadataIndex, [&] {
    for (const mcap::MetadataIndex& m : metadata_indexes) internal::WriteMetadataIndex(sw, m);
  });
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const mcap::SummaryOffset& g : groups) internal::WriteSummaryOffset(sw, g);

  // Footer: its CRC covers the summary and summary offset sections and the footer's own opcode,
  // length, summary_start and summary_offset_start (everything before the CRC field).
  mcap::Footer footer{summary_start, summary_offset_start, 0};
  std::vector<std::uint8_t> footer_bytes;
  ByteWriter fw(footer_bytes);
  internal::WriteFooter(fw, footer);
  Crc32 summary_crc;
  summary_crc.Update(summary);
  summary_crc.Update(std::span<const std::uint8_t>(footer_bytes).first(footer_bytes.size() - 4));
  footer.summary_crc = summary_crc.value();
  footer_bytes.clear();
  internal::WriteFooter(fw, footer);
  summary.insert(summary.end(), footer_bytes.begin(), footer_bytes.end());
  summary.insert(summary.end(), mcap::kMagic.begin(), mcap::kMagic.end());
  if (core::Status s = Emit(summary); !s) return s;
  if (core::Status s = sink_->Close(); !s) {
    failed_ = s.error();
    return s;
  }
  return core::Ok{};
}

}  // namespace framegraph::recording
