#pragma once

// `--mcap FILE` of lookup and batch --local: the frame graph loaded from a recording, offline.

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "framegraph/core/time.h"
#include "framegraph/recording/recording_loader.h"

namespace framegraph::cli {

/// Loads `path` (recording::LoadRecordingFile) with `cache_time` (default: the whole recording).
/// On failure prints "framegraph COMMAND: <error naming the offset>" and returns nullopt; warns on
/// stderr about transforms the graph refused.
std::optional<recording::LoadedRecording> LoadRecordingForCommand(const std::string& path,
                                                                  std::optional<core::Duration> cache_time,
                                                                  std::string_view command);

}  // namespace framegraph::cli
