#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <vector>

#include "framegraph/core/result.h"
#include "framegraph/recording/mcap_format.h"

namespace framegraph::recording {

/// What the summary section says (empty maps when the file has none).
struct McapSummary {
  bool present = false;  ///< the footer points at a summary section
  std::map<std::uint16_t, mcap::Schema> schemas;
  std::map<std::uint16_t, mcap::Channel> channels;
  std::vector<mcap::ChunkIndex> chunk_indexes;  ///< in file order
  std::optional<mcap::Statistics> statistics;
  std::vector<mcap::MetadataIndex> metadata_indexes;
};

/// Reads an MCAP file held in memory (e.g. a MappedFile), from the published specification.
///
/// Trust nothing: every length, offset and count is checked against the bytes before use, every
/// CRC that the file carries (chunks, data section, summary) is verified, and every failure is a
/// Result error (ErrorCode::kParse) that names the file offset where it was found and what was
/// wrong, e.g. "truncated: Chunk record at offset 4096 declares 1048600 bytes of content but the
/// data section has only 5000 left". Nothing here throws or aborts on any input (the fuzz target
/// fuzz/mcap_reader_fuzzer.cc holds it to that). Compressed chunks are reported as unsupported.
///
/// The bytes must outlive the reader and every MessageView it hands out. Copyable; const methods
/// may run concurrently.
class McapReader {
 public:
  /// Checks the magic at both ends, the Header and the Footer, and reads the summary section
  /// (checking its CRC) if the footer points at one.
  static core::Result<McapReader> Open(std::span<const std::uint8_t> bytes);

  const mcap::Header& header() const { return header_; }
  const mcap::Footer& footer() const { return footer_; }
  const McapSummary& summary() const { return summary_; }

  /// Callbacks for ReadAll; a callback that returns an error stops the read with that error.
  /// Empty callbacks are skipped.
  struct Visitor {
    std::function<core::Status(const mcap::Schema&)> on_schema;
    std::function<core::Status(const mcap::Channel&)> on_channel;
    std::function<core::Status(const mcap::MessageView&)> on_message;
    std::function<core::Status(const mcap::Metadata&)> on_metadata;
  };
  /// Reads the data section from the Header to Data End, in file order, inside chunks too.
  /// Checks each chunk's CRC and the data section CRC, that records fit, that a Message's
  /// channel and a Channel's schema were defined before it, and that two definitions of one id
  /// agree (with each other and with the summary).
  core::Status ReadAll(const Visitor& visitor) const;

  struct IndexedQuery {
    std::set<std::uint16_t> channels;  ///< empty: every channel
    std::uint64_t start_time = 0;      ///< log times in [start_time, end_time]
    std::uint64_t end_time = UINT64_MAX;
  };
  /// The messages `query` selects, found through the summary's chunk indexes and each chunk's
  /// message indexes (only chunks that overlap the time range are read), in file order. Checks
  /// each chunk read (CRC, bounds) and that every index entry points at a Message with that
  /// channel and log time. Needs a summary with chunk indexes.
  core::Status ReadIndexed(const IndexedQuery& query,
                           const std::function<core::Status(const mcap::MessageView&)>& on_message) const;

  /// The Metadata record `index` points at.
  core::Result<mcap::Metadata> ReadMetadata(const mcap::MetadataIndex& index) const;

  std::size_t size() const { return bytes_.size(); }

 private:
  explicit McapReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  core::Status ReadSummary();

  std::span<const std::uint8_t> bytes_;
  mcap::Header header_;
  std::uint64_t data_start_ = 0;  // first byte after the Header record
  std::uint64_t footer_offset_ = 0;
  mcap::Footer footer_;
  McapSummary summary_;
};

}  // namespace framegraph::recording
