// libFuzzer target: the Request sample, as framegraphd decodes and answers it. A structured input
// (fuzz_wire.h) becomes a framegraph_wire_Request of up to 16 ops with any discriminators, numbers
// and strings; every op goes through transport::FromWire and the server's Dispatcher over a real
// graph (timers run by hand at the end), and every result back through the reply mapping. Any
// crash, hang, sanitizer report or escaping exception is a finding.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "framegraph/core/frame_graph.h"
#include "framegraph/server/dispatcher.h"
#include "framegraph/transport/wire_mapping.h"
#include "fuzz_wire.h"

namespace {

using framegraph::server::Timers;

class ManualTimers final : public Timers {
 public:
  void At(Clock::time_point at, std::function<void()> fn) override { pending_.emplace(at, std::move(fn)); }
  void RunAll() {
    while (!pending_.empty()) {
      auto fn = std::move(pending_.begin()->second);
      pending_.erase(pending_.begin());
      fn();
    }
  }

 private:
  std::multimap<Clock::time_point, std::function<void()>> pending_;
};

struct Sink final : framegraph::server::Responder, framegraph::server::PoseStreamRegistry,
                    framegraph::server::StatsSource {
  void Respond(const framegraph::server::RequestContext&, std::vector<framegraph::core::ServiceResult> r) override {
    RoundTrip(r);
  }
  framegraph::core::Status Create(const framegraph::core::CreateStreamOp&) override { return framegraph::core::Ok{}; }
  framegraph::core::Status Delete(const framegraph::core::DeleteStreamOp&) override { return framegraph::core::Ok{}; }
  void GraphChanged() override {}
  framegraph::core::StatsSnapshot Snapshot() override { return {}; }

  static void RoundTrip(const std::vector<framegraph::core::ServiceResult>& results) {
    const framegraph::transport::WireReply wire(framegraph::transport::Guid128{1, 2}, 3, results);
    for (std::uint32_t i = 0; i < wire.get().results._length; ++i) {
      (void)framegraph::transport::FromWire(wire.get().results._buffer[i]);
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  framegraph::fuzz::Arena arena(in);
  std::vector<framegraph_wire_Op> ops;
  const std::uint32_t n = arena.U32(16);
  for (std::uint32_t i = 0; i < n && arena.more(); ++i) ops.push_back(arena.Op());

  framegraph::core::FrameGraph graph;
  ManualTimers timers;
  Sink sink;
  framegraph::server::DispatchLimits limits;
  limits.max_pending_waits = 8;
  framegraph::server::Dispatcher dispatcher(graph, sink, sink, timers, sink, limits);
  const framegraph::server::RequestContext ctx{{1, 2}, 3, Timers::Clock::now()};
  std::vector<framegraph::core::ServiceResult> results;
  for (const framegraph_wire_Op& op : ops) {
    framegraph::core::Result<framegraph::core::ServiceOp> decoded = framegraph::transport::FromWire(op);
    if (ops.size() > 1) {
      results.push_back(dispatcher.DispatchInBatch(decoded, ctx));
    } else if (decoded) {
      if (auto r = dispatcher.Dispatch(*decoded, ctx)) results.push_back(std::move(*r));
    }
  }
  Sink::RoundTrip(results);
  timers.RunAll();  // wait_for_transform timeouts answer now
  return 0;
}
