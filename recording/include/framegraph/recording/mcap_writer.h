#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "framegraph/core/result.h"
#include "framegraph/recording/crc32.h"
#include "framegraph/recording/mcap_format.h"
#include "framegraph/recording/output_sink.h"

namespace framegraph::recording {

struct McapWriterOptions {
  std::string profile = "ros2";
  std::string library = "framegraph";
  /// A chunk is closed once its records reach this many bytes...
  std::size_t chunk_size = 1u << 20;
  /// ...or once it spans this much log time, so a long quiet recording still lands on disk.
  std::uint64_t chunk_duration_ns = 5'000'000'000;
  /// Bounds on what WriteLatched remembers (see there). Beyond them new keys are not remembered
  /// (counted in latched_dropped()); existing keys are still updated.
  std::size_t max_latched_messages = 1024;
  std::size_t max_latched_bytes = 16u << 20;
};

/// Writes an MCAP file from start to end, in one pass (no seeking), so it can write to a pipe:
///
///   magic, Header,
///   data section: Chunks (uncompressed, each with its CRC-32; a channel's Schema and Channel
///     records go into the chunk of its first message), each followed by one Message Index per
///     channel in it; Metadata records; Data End (with the CRC-32 of every byte before it);
///   summary section: every Schema, every Channel, Statistics, a Chunk Index per chunk, a
///     Metadata Index per metadata record, each group once and in that order;
///   summary offset section: one Summary Offset per group;
///   Footer (with the CRC-32 of the summary and summary offset sections), magic.
///
/// Latched messages: WriteLatched() also remembers the message under (channel, key), and every
/// later chunk starts with a copy of each remembered message: same channel, sequence, publish
/// time and bytes, log time = that of the message that opened the chunk. So a reader that seeks
/// to any chunk finds the latest static transforms of every publisher in it. Readers that want
/// each message once skip a (channel, sequence) they have already seen on a latched channel; the
/// writer's Metadata record "framegraph" says so (key "latched_repeats").
///
/// Errors: a failed sink write is returned and sticks (every later call returns it). Adding a
/// channel with an unknown schema id, or more than 65535 channels, throws std::invalid_argument.
/// Not thread-safe. Non-copyable.
class McapWriter {
 public:
  /// Writes the magic and the Header to `sink`.
  static core::Result<std::unique_ptr<McapWriter>> Create(std::unique_ptr<OutputSink> sink,
                                                          McapWriterOptions options = {});
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Returns the new schema's id (1, 2, ...).
  std::uint16_t AddSchema(std::string name, std::string encoding, std::string data);
  /// Returns the new channel's id (1, 2, ...). `schema_id` 0 means none.
  std::uint16_t AddChannel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                           mcap::KeyValues metadata);
  /// A Metadata record, written when the file is closed.
  void AddMetadata(std::string name, mcap::KeyValues metadata);

  /// Appends one message. Times are nanoseconds since the epoch.
  core::Status Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::span<const std::uint8_t> data);
  /// Write(), and remembers the message as the latest of (channel_id, key) to repeat at the
  /// start of every later chunk (class comment). `key` tells publishers apart.
  core::Status WriteLatched(std::uint16_t channel_id, std::uint64_t key, std::uint32_t sequence,
                            std::uint64_t log_time, std::uint64_t publish_time, std::span<const std::uint8_t> data);

  /// Closes the open chunk (if any) now, e.g. because the recording went quiet.
  core::Status CloseChunk();
  /// Log time at which the open chunk started, if one is open.
  std::optional<std::uint64_t> open_chunk_start() const;
  /// Finishes the file (data end, summary, footer) and closes the sink. Idempotent.
  core::Status Close();

  std::uint64_t bytes_written() const { return offset_; }
  /// Bytes of the open chunk, not yet written (bytes_written() + this: the file's size so far).
  std::uint64_t bytes_buffered() const { return chunk_.size(); }
  /// Message records written, repeats included (what Statistics.message_count says).
  std::uint64_t message_count() const { return statistics_.message_count; }
  std::uint32_t chunk_count() const { return statistics_.chunk_count; }
  std::uint64_t latched_dropped() const { return latched_dropped_; }

 private:
  McapWriter(std::unique_ptr<OutputSink> sink, McapWriterOptions options);
  core::Status Emit(std::span<const std::uint8_t> bytes);
  core::Status Append(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                      std::uint64_t publish_time, std::span<const std::uint8_t> data,
                      std::optional<std::uint64_t> latched_key);
  void AddToChunk(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
                  std::span<const std::uint8_t> data);
  void Remember(std::uint16_t channel_id, std::uint64_t key, std::uint32_t sequence, std::uint64_t publish_time,
                std::span<const std::uint8_t> data);

  std::unique_ptr<OutputSink> sink_;
  McapWriterOptions options_;
  std::optional<core::Error> failed_;
  bool closed_ = false;
  std::uint64_t offset_ = 0;
  Crc32 data_crc_;  // every byte written before the Data End record, magic and header included
  bool in_data_section_ = true;

  std::vector<mcap::Schema> schemas_;    // id = index + 1
  std::vector<mcap::Channel> channels_;  // id = index + 1
  std::vector<bool> schema_written_;
  std::vector<bool> channel_written_;
  std::vector<mcap::Metadata> metadata_;

  // The open chunk.
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_ = 0;
  std::uint64_t chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_entries_;

  struct Latched {
    std::uint32_t sequence = 0;
    std::uint64_t publish_time = 0;
    std::vector<std::uint8_t> data;
  };
  std::map<std::pair<std::uint16_t, std::uint64_t>, Latched> latched_;
  std::size_t latched_bytes_ = 0;
  std::uint64_t latched_dropped_ = 0;

  std::vector<mcap::ChunkIndex> chunk_indexes_;
  mcap::Statistics statistics_;
};

}  // namespace framegraph::recording
