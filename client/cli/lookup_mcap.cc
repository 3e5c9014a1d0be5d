// `framegraph lookup --mcap FILE`: LookupCommand's offline path, kept apart from the live one.
#include <iostream>

#include "lookup_command.h"
#include "offline_recording.h"

namespace framegraph::cli {

int LookupCommand::RunFromRecording(core::TimePoint time, core::TimePoint source_time) const {
  if (watch_) {
    std::cerr << "framegraph lookup: --watch needs the live service (a recording does not change); drop --mcap or "
                 "--watch\n";
    return 2;
  }
  const std::optional<recording::LoadedRecording> loaded = LoadRecordingForCommand(mcap_, std::nullopt, "lookup");
  if (!loaded) return 1;
  // The same times as the live lookup, checked as it checks them (0 = latest common time).
  const core::FrameGraph& graph = *loaded->graph;
  const core::Result<core::StampedTransform> X =
      fixed_.empty() ? graph.Lookup(target_, source_, core::QueryTime::FromEdge(time))
                     : graph.Lookup(target_, core::QueryTime::FromEdge(time), source_, core::QueryTime::FromEdge(source_time),
                                    fixed_);
  if (!X) {
    std::cerr << "framegraph lookup: " << target_ << " <- " << source_ << ": " << core::ToString(X.error().code) << ": "
              << X.error().message << '\n';
    return 1;
  }
  // "age" is measured from the end of the recording: what a live lookup would have said then.
  PrintPose(target_, source_, *X, core::FromNanoseconds(static_cast<std::int64_t>(loaded->report.last_log_time)),
            std::cout);
  return 0;
}

}  // namespace framegraph::cli
