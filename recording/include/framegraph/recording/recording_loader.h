#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/result.h"
#include "framegraph/core/time.h"

namespace framegraph::recording {

struct LoadOptions {
  /// Dynamic history kept per frame. Default: the span of the recording's dynamic stamps plus
  /// one second, so that every recorded sample stays in the graph.
  std::optional<core::Duration> cache_time;
};

/// What a load found.
struct LoadReport {
  std::uint64_t messages = 0;        ///< transform messages read (latched repeats not counted)
  std::uint64_t latched_repeats = 0;  ///< repeats of static messages skipped (McapWriter::WriteLatched)
  std::uint64_t transforms = 0;      ///< transforms the graph took
  std::uint64_t rejected = 0;        ///< transforms the graph refused (as framegraphd would drop them)
  std::vector<std::string> rejections;  ///< the first few refusals' reasons
  std::uint64_t other_messages = 0;  ///< messages on channels that are not transform topics (skipped)
  std::vector<std::string> other_topics;
  core::TimePoint first_stamp{};  ///< dynamic transforms' earliest and latest stamps (0 if none)
  core::TimePoint last_stamp{};
  std::uint64_t first_log_time = 0;  ///< earliest and latest log time of a transform message
  std::uint64_t last_log_time = 0;
  core::Duration cache_time{};  ///< what the graph was made with
};

struct LoadedRecording {
  std::unique_ptr<core::FrameGraph> graph;
  LoadReport report;
};

/// Fills a frame graph from an MCAP recording: every message on a channel whose schema is
/// tf2_msgs/msg/TFMessage or framegraph::wire::TransformBatch (static when the topic's last
/// element is "tf_static"), set through core::Execute exactly as framegraphd ingests it. Other
/// channels are skipped and listed.
///
/// Errors (kParse), each naming a file offset: anything McapReader reports (truncation, magic,
/// CRC, structure), a channel on a topic named tf or tf_static whose schema is not one of the
/// two (unknown schema), a transform channel whose message encoding is not cdr, and a message
/// whose CDR does not decode.
core::Result<LoadedRecording> LoadRecording(std::span<const std::uint8_t> file, const LoadOptions& options = {});
/// The same for a file (mapped, not copied); errors start with the path.
core::Result<LoadedRecording> LoadRecordingFile(const std::string& path, const LoadOptions& options = {});

}  // namespace framegraph::recording
