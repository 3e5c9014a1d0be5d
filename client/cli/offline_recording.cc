#include "offline_recording.h"

#include <iostream>

namespace framegraph::cli {

std::optional<recording::LoadedRecording> LoadRecordingForCommand(const std::string& path,
                                                                  std::optional<core::Duration> cache_time,
                                                                  std::string_view command) {
  recording::LoadOptions options;
  options.cache_time = cache_time;
  core::Result<recording::LoadedRecording> loaded = recording::LoadRecordingFile(path, options);
  if (!loaded) {
    std::cerr << "framegraph " << command << ": " << loaded.error().message << '\n';
    return std::nullopt;
  }
  const recording::LoadReport& report = loaded->report;
  if (report.rejected > 0) {
    std::cerr << "framegraph " << command << ": warning: " << path << ": the graph refused " << report.rejected
              << " recorded transforms (as framegraphd would have), e.g. " << report.rejections.front() << '\n';
  }
  return std::move(*loaded);
}

}  // namespace framegraph::cli
