#include "publisher.h"

#include <chrono>
#include <vector>

#include "framegraph/transport/entity.h"
#include "clock.h"
#include "trajectory.h"

namespace framegraph::load {
namespace {
BroadcasterQos PublisherQos(const Options& o) {
  BroadcasterQos qos;
  qos.history_depth = o.publisher_history;  // 0: KEEP_ALL
  qos.max_blocking = std::chrono::seconds(10);
  return qos;
}
}  // namespace

LoadPublisher::LoadPublisher(const Options& o, Client& client)
    : o_(o), broadcaster_(client, "framegraph-load", PublisherQos(o)) {}

LoadPublisher::~LoadPublisher() { Stop(); }

void LoadPublisher::Start() {
  thread_ = std::thread([this] { Run(); });
}

void LoadPublisher::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void LoadPublisher::Run() {
  const Trajectory traj(o_.frames, o_.depth, o_.t0_ns);
  const auto period_ns = static_cast<std::int64_t>(1e9 / o_.publish_hz);
  std::vector<core::SetRequest> chunk;
  chunk.reserve(static_cast<std::size_t>(o_.publish_batch));
  const auto flush = [&] {
    try {
      broadcaster_.SendTransforms(chunk);
      sent_.fetch_add(chunk.size(), std::memory_order_relaxed);
      samples_.fetch_add(1, std::memory_order_relaxed);
    } catch (const transport::DdsError&) {
      send_errors_.fetch_add(chunk.size(), std::memory_order_relaxed);  // counted, reported, checked
    }
    const std::int64_t now_ns = SteadyNs();
    if (first_ns_.load(std::memory_order_relaxed) == 0) first_ns_.store(now_ns);
    last_ns_.store(now_ns, std::memory_order_relaxed);
    chunk.clear();
  };
  // The first stamp is t0 itself; tick k is published at its own stamp's wall time.
  for (std::int64_t k = 0; !stop_.load(std::memory_order_relaxed); ++k) {
    const std::int64_t stamp = o_.t0_ns + k * period_ns;
    const std::int64_t wait_ns = stamp - SystemNs();
    if (wait_ns > 0) {
      std::this_thread::sleep_for(std::chrono::nanoseconds(wait_ns));
    } else if (wait_ns < -period_ns) {
      late_ticks_.fetch_add(1, std::memory_order_relaxed);
    }
    for (int i = 0; i < o_.frames; ++i) {
      chunk.push_back(MakeSet(Trajectory::Name(traj.Parent(i)), Trajectory::Name(i), core::FromNanoseconds(stamp),
                              traj.Link(i, stamp), false));
      if (static_cast<int>(chunk.size()) == o_.publish_batch || i + 1 == o_.frames) flush();
    }
    ticks_.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace framegraph::load
