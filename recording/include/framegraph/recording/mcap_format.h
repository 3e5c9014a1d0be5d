#pragma once

// The MCAP container format (https://mcap.dev/spec, major version 0), as records in memory.
// Written from the published specification; shared by McapWriter and McapReader.
//
// Every multi-byte integer is little-endian; a String is a uint32 byte length and UTF-8 bytes; a
// Map is a uint32 byte length and its entries; a Timestamp is uint64 nanoseconds (here: since the
// Unix epoch). A record is <opcode u8><content length u64><content>.

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>

namespace framegraph::recording::mcap {

/// 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n': starts and ends every file ('0' is the major version).
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};
/// "Chunk", "Message", ...; "unknown opcode 0x42" otherwise (for error messages).
std::string OpcodeName(std::uint8_t opcode);

/// Opcode (1) + content length (8).
inline constexpr std::uint64_t kRecordPrefixSize = 9;
/// The Footer's content: summary_start, summary_offset_start, summary_crc.
inline constexpr std::uint64_t kFooterContentSize = 8 + 8 + 4;

using KeyValues = std::map<std::string, std::string>;

struct Header {
  std::string profile;  ///< e.g. "ros2"
  std::string library;  ///< free text naming the writer
};

/// How a channel's messages are described. Ids are unique in a file and never 0.
struct Schema {
  std::uint16_t id = 0;
  std::string name;      ///< e.g. "tf2_msgs/msg/TFMessage"
  std::string encoding;  ///< e.g. "ros2msg", "omgidl"
  std::string data;      ///< the definition text (bytes)
  std::uint64_t offset = 0;  ///< reader: file offset of the record this came from
};

/// One stream of messages on a topic.
struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr"
  KeyValues metadata;            ///< ros2 profile: "offered_qos_profiles"
  std::uint64_t offset = 0;      ///< reader: file offset of the record this came from
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  ///< the whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  ///< channel → file offset
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct Metadata {
  std::string name;
  KeyValues metadata;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

struct Footer {
  std::uint64_t summary_start = 0;         ///< 0: no summary section
  std::uint64_t summary_offset_start = 0;  ///< 0: no summary offset section
  std::uint32_t summary_crc = 0;           ///< 0: not available
};

/// A message as read: a view into the file's bytes, valid while the reader's bytes are.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      ///< when the recorder received it
  std::uint64_t publish_time = 0;  ///< when the publisher sent it
  std::span<const std::uint8_t> data;
  std::uint64_t offset = 0;  ///< file offset of the Message record (chunks are uncompressed)
};

}  // namespace framegraph::recording::mcap
