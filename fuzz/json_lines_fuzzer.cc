// libFuzzer target: the JSON-lines batch contract (client/json_codec.h), the decoder behind
// `framegraph batch` and `batch --local`. Each input is a sequence of lines run against one graph,
// so sets followed by lookups reach deep into core::Execute. Any crash, hang, sanitizer report or
// exception escaping the codec is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "framegraph/client/json_codec.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  framegraph::core::FrameGraph graph;
  std::string_view input(reinterpret_cast<const char*>(data), size);
  int lines = 0;
  while (!input.empty() && lines++ < 64) {
    const std::size_t nl = input.find('\n');
    const std::string_view line = input.substr(0, nl);
    input = nl == std::string_view::npos ? std::string_view() : input.substr(nl + 1);
    const framegraph::client::ParsedLine parsed = framegraph::client::ParseLine(line);
    const framegraph::core::Reply reply = parsed.request ? framegraph::core::Execute(graph, *parsed.request)
                                                         : framegraph::core::Reply(parsed.request.error());
    const std::string text = framegraph::client::FormatReply(reply, parsed.id);
    if (text.empty() || text.find('\n') != std::string::npos) __builtin_trap();  // one line, always
  }
  return 0;
}
