// libFuzzer target: the shared-memory segment's reader (core/segment.h). A live segment is built
// once (a FrameGraph mirrored into it: a chain, statics, a second tree, a truncated ring); each
// input is a list of (offset, byte) mutations applied to a copy of it, which SegmentView then
// opens and answers lookups, time travel, can_transform and frames on. No byte pattern may crash a
// reader, trip a sanitizer or hang it (libFuzzer's -timeout): only errors and refusals.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "framegraph/client/json_codec.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/segment.h"

namespace {

using framegraph::core::SegmentCapacity;

constexpr SegmentCapacity kCapacity{8, 8, 32};

struct Live {
  Live() : bytes(*framegraph::core::SegmentBytes(kCapacity)) {
    memory = static_cast<std::byte*>(::operator new(bytes, std::align_val_t{64}));
    std::memset(memory, 0, bytes);
    writer = new framegraph::core::SegmentWriter(memory, bytes, kCapacity, 1, std::chrono::seconds(10));
    framegraph::core::FrameGraphOptions o;
    o.segment = writer;
    graph = new framegraph::core::FrameGraph(o);
    const char* sets[] = {
        R"({"op":"set","parent":"map","child":"odom","stamp":1,"translation":{"x":1,"y":0,"z":0}})",
        R"({"op":"set","parent":"map","child":"odom","stamp":2,"rotation":{"w":0.7,"x":0,"y":0,"z":0.7}})",
        R"({"op":"set","parent":"odom","child":"base","stamp":1.5})",
        R"({"op":"set","parent":"odom","child":"base","stamp":2.5})",
        R"({"op":"set","parent":"base","child":"laser","stamp":0,"static":true})",
        R"({"op":"set","parent":"w","child":"island","stamp":3})",
    };
    for (const char* s : sets) (void)framegraph::core::Execute(*graph, *framegraph::client::ParseRequestLine(s));
    for (int i = 0; i < 12; ++i) {  // more than the ring holds: truncated
      (void)framegraph::core::Execute(*graph, *framegraph::client::ParseRequestLine(
                                                   R"({"op":"set","parent":"base","child":"arm","stamp":)" +
                                                   std::to_string(1 + i) + "}"));
    }
    const char* reads[] = {
        R"({"op":"lookup","target":"map","source":"laser"})",
        R"({"op":"lookup","target":"map","source":"laser","time":1.75})",
        R"({"op":"lookup","target":"laser","source":"island","time":2})",
        R"({"op":"lookup","target":"arm","source":"map","time":2})",
        R"({"op":"lookup","target":"base","target_time":2,"source":"odom","source_time":1.6,"fixed":"map"})",
        R"({"op":"can_transform","target":"map","source":"arm","time":11})",
        R"({"op":"can_transform","target":"nope","source":"map"})",
        R"({"op":"transform_point","target":"map","source":"base","time":2,"point":{"x":1,"y":2,"z":3}})",
        R"({"op":"frames"})",
    };
    for (const char* r : reads) requests.push_back(*framegraph::client::ParseRequestLine(r));
  }
  std::size_t bytes;
  std::byte* memory;
  framegraph::core::SegmentWriter* writer;
  framegraph::core::FrameGraph* graph;
  std::vector<framegraph::core::Request> requests;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Live live;  // never destroyed: the fuzzer exits without unwinding
  // The copy at the same alignment as a mapping (page-aligned in life; 64 suffices here).
  static std::byte* copy = static_cast<std::byte*>(::operator new(live.bytes, std::align_val_t{64}));
  std::memcpy(copy, live.memory, live.bytes);
  // Each 3 input bytes: a 16-bit offset (scaled over the segment) and the byte to store there.
  for (std::size_t i = 0; i + 3 <= size && i < 3 * 256; i += 3) {
    const std::size_t at = (static_cast<std::size_t>(data[i]) | static_cast<std::size_t>(data[i + 1]) << 8) *
                           live.bytes / 65536;
    copy[at] = static_cast<std::byte>(data[i + 2]);
  }
  // The size the reader believes it mapped may be cut short too.
  std::size_t mapped = live.bytes;
  if (size % 3 == 1) mapped = live.bytes * data[size - 1] / 255;
  framegraph::core::Result<framegraph::core::SegmentView> view = framegraph::core::SegmentView::Open(copy, mapped);
  if (!view) return 0;
  for (const framegraph::core::Request& r : live.requests) {
    const std::optional<framegraph::core::Reply> reply = view->Execute(r);
    if (reply) {
      const std::string text = framegraph::client::FormatReply(*reply);
      if (text.empty()) __builtin_trap();
    }
  }
  return 0;
}
