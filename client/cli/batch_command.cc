#include "batch_command.h"

#include <cmath>
#include <iostream>
#include <optional>
#include <string>

#include "framegraph/client/json_codec.h"
#include "framegraph/core/frame_graph.h"
#include "offline_recording.h"
#include "remote_batch.h"

namespace framegraph::cli {

bool RunBatchLoop(std::istream& in, std::ostream& out, const RequestExecutor& execute) {
  std::string line;
  while (std::getline(in, line)) {
    client::ParsedLine parsed = client::ParseLine(line);
    const core::Reply reply = parsed.request ? execute(*parsed.request) : core::Reply(parsed.request.error());
    out << client::FormatReply(reply, parsed.id) << '\n' << std::flush;
    if (!out) return false;
  }
  return true;
}

CLI::App* BatchCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "batch",
      "Answer JSON requests, one per line on stdin, with one JSON reply line each on stdout "
      "(contract: docs/batch.md).");
  app->add_flag("--local", local_, "Answer from an in-process frame graph instead of the framegraphd service");
  cache_time_option_ =
      app->add_option("--cache-time", cache_time_s_,
                      "With --local: seconds of dynamic history kept per frame (with --mcap: default the whole "
                      "recording)")
          ->capture_default_str()
          ->check(CLI::Range(1e-9, 9.2e9));
  app->add_option("--mcap", mcap_,
                  "With --local: start from the frame graph of this MCAP recording (framegraph record), offline");
  flags_.Add(app, "Without --local: seconds to wait for the service, and for each reply");
  flags_.AddVia(app);
  app->footer(
      "Example:\n"
      "  echo '{\"op\":\"convert\",\"from\":{\"rpy\":{\"roll\":0,\"pitch\":0,\"yaw\":90,\"degrees\":true}},"
      "\"to\":\"quaternion\"}' | framegraph batch --local\n"
      "Exit status: 0 when stdin is exhausted (error replies are data, not failures), 1 if stdout "
      "fails, 2 on usage errors.");
  return app;
}

int BatchCommand::Run() {
  if (!local_ && !mcap_.empty()) {
    std::cerr << "framegraph batch: --mcap answers offline, from the recording: add --local\n";
    return 2;
  }
  if (!local_) {
    std::ios::sync_with_stdio(false);
    return RunRemoteBatch(flags_, std::cin, std::cout);
  }
  core::FrameGraphOptions options;
  options.cache_time = core::Duration(static_cast<std::int64_t>(std::llround(cache_time_s_ * 1e9)));
  std::optional<recording::LoadedRecording> recorded;
  if (!mcap_.empty()) {
    const bool cache_time_given = cache_time_option_ != nullptr && cache_time_option_->count() > 0;
    recorded = LoadRecordingForCommand(mcap_, cache_time_given ? std::optional(options.cache_time) : std::nullopt,
                                       "batch");
    if (!recorded) return 1;
  }
  std::optional<core::FrameGraph> fresh;
  if (!recorded) fresh.emplace(options);
  core::FrameGraph& graph = recorded ? *recorded->graph : *fresh;
  std::ios::sync_with_stdio(false);
  const bool ok = RunBatchLoop(std::cin, std::cout,
                               [&graph](const core::Request& request) { return core::Execute(graph, request); });
  if (!ok) {
    std::cerr << "framegraph batch: cannot write to stdout\n";
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
