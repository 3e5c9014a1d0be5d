// libFuzzer target: the transform topics as framegraphd ingests them — framegraph/tf(_static)'s
// TransformBatch and ROS 2's rt/tf(_static) TFMessage, decoded by transport::FromWire / FromRos
// and set into one graph (the checks of server/ingest.cc are core::Execute's), interleaved with
// lookups between the frames the input names. Any crash, hang, sanitizer report or escaping
// exception is a finding; so is a graph that answers a lookup between two frames it never held.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/transport/wire_mapping.h"
#include "fuzz_wire.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  framegraph::fuzz::Arena arena(in);
  framegraph::core::FrameGraphOptions options;
  options.cache_time = std::chrono::seconds(in.ConsumeIntegralInRange<int>(1, 20));
  framegraph::core::FrameGraph graph(options);
  for (int round = 0; round < 32 && arena.more(); ++round) {
    const bool is_static = arena.Bool();
    const bool ros = arena.Bool();
    std::vector<framegraph::core::SetRequest> sets;
    const std::uint32_t n = arena.U32(8);
    if (ros) {
      std::vector<geometry_msgs_msg_dds__TransformStamped_> items;
      for (std::uint32_t i = 0; i < n; ++i) items.push_back(arena.RosStamped());
      for (const auto& t : items) sets.push_back(framegraph::transport::FromRos(t, is_static, "rt/tf"));
    } else {
      std::vector<framegraph_wire_StampedTransform> items;
      for (std::uint32_t i = 0; i < n; ++i) items.push_back(arena.Stamped());
      framegraph_wire_TransformBatch batch{};
      batch.authority = arena.Str();
      batch.transforms._length = batch.transforms._maximum = static_cast<std::uint32_t>(items.size());
      batch.transforms._buffer = items.data();
      const std::string_view authority = framegraph::transport::AuthorityOf(batch);
      for (std::uint32_t i = 0; i < batch.transforms._length; ++i) {
        sets.push_back(framegraph::transport::FromWire(batch.transforms._buffer[i], is_static, authority));
      }
    }
    for (const auto& s : sets) (void)framegraph::core::Execute(graph, framegraph::core::Request(s));
    const framegraph_wire_QueryArgs q = arena.Query();
    framegraph::core::TransformQuery query{q.target, q.source, framegraph::transport::FromWire(q.time), std::nullopt};
    const framegraph::core::Reply r = framegraph::core::Execute(graph, framegraph::core::Request(framegraph::core::LookupRequest{query}));
    if (!framegraph::core::IsError(r) && query.target != query.source &&
        (!graph.FindFrame(query.target) || !graph.FindFrame(query.source))) {
      __builtin_trap();  // a transform between frames the graph does not hold
    }
  }
  return 0;
}
