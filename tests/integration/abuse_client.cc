// framegraph-abuse-client: the unlucky and hostile peers of issue 11, as a separate process so
// that tests and tests/bench/abuse.sh can start, kill and repeat them.
//
//   flood  --domain D [--ms 500] [--depth 64]   pipelined lookups for MS ms, then _exit with
//                                                calls still in flight (no clean-up at all)
//   madeup --domain D [--count 20000]           requests naming made-up client ids
//   waits  --domain D [--count 1100]            wait_for_transform requests that never finish,
//                                                then a normal exit (the waits must die with it)
//   batches --domain D [--ms 8000] [--depth 8] [--count 4096]
//                                                pipelined batches of COUNT lookups for MS ms
//   once   --domain D                           one ping, exit 0 when answered
//
// Exit codes: 0 done, 1 failed, 2 usage.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "framegraph/client/client.h"
#include "framegraph/transport/client_channel.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/wire_mapping.h"

namespace {

using namespace std::chrono_literals;
using framegraph::core::kTimeZero;

int Usage() {
  std::fprintf(stderr,
               "usage: framegraph-abuse-client flood|madeup|waits|batches|once --domain D [--ms N] [--depth N] "
               "[--count N]\n");
  return 2;
}

int Flood(int domain, int ms, int depth) {
  framegraph::client::ClientOptions options;
  options.domain_id = domain;
  auto* client = new framegraph::client::Client(options);  // never deleted: the process dies mid-flight
  if (!client->WaitForServer(10s)) return 1;
  std::atomic<bool> running{true};
  std::function<void()> next;
  next = [&] {
    if (!running.load()) return;
    client->LookupAsync("world", "base", kTimeZero, 5s, [&](framegraph::client::Client::StampedResult) { next(); });
  };
  for (int i = 0; i < depth; ++i) next();
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  // Requests still queued in the server and in flight: the client vanishes without a goodbye.
  std::fflush(stdout);
  _exit(0);
}

int MadeUp(int domain, int count) {
  framegraph::transport::Participant participant(static_cast<dds_domainid_t>(domain));
  framegraph::transport::ClientChannel channel(participant.get(), [](const framegraph_wire_Reply&) {});
  if (!channel.WaitConnected(10s)) return 1;
  std::mt19937_64 rng(std::random_device{}());
  for (int i = 0; i < count; ++i) {
    framegraph_wire_Request request{};
    request.header.client_hi = rng();
    request.header.client_lo = rng();
    request.header.seq = static_cast<std::uint64_t>(i) + 1;
    while (!channel.TrySend(request)) std::this_thread::sleep_for(100us);
    // Paced: made-up ids get no replies to pace by, and a sample lost on a loaded machine can only
    // be retransmitted while it is among the writer's last kRequestHistory (KEEP_LAST); 2000
    // unpaced sends lost 65 once. The test counts refusals, so every request must arrive.
    if (i % 16 == 15) std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(200ms);  // let the last samples go out before the participant does
  return 0;
}

int Waits(int domain, int count) {
  // Raw requests, not framegraph::client: its window (at most 62 calls in flight per replica,
  // client/src/call_engine.h) would hold all but 62 of these back, and the server's cap per client
  // (1024 waits) is for clients that do not hold back.
  framegraph::transport::Participant participant(static_cast<dds_domainid_t>(domain));
  std::atomic<int> refused{0};
  framegraph::transport::ClientChannel channel(participant.get(), [&refused](const framegraph_wire_Reply& reply) {
    if (reply.results._length == 1 && framegraph::core::IsError(framegraph::transport::FromWire(reply.results._buffer[0]))) {
      refused.fetch_add(1);
    }
  });
  if (!channel.WaitConnected(10s)) return 1;
  std::vector<framegraph::core::ServiceOp> ops;
  ops.emplace_back(framegraph::core::WaitOp{
      framegraph::core::TransformQuery{"never", "appears", kTimeZero, std::nullopt}, std::chrono::hours(1)});
  for (int i = 0; i < count; ++i) {
    framegraph::transport::WireRequest request(channel.id(), static_cast<std::uint64_t>(i) + 1, ops);
    while (!channel.TrySend(request.get())) std::this_thread::sleep_for(100us);
    // Paced, as MadeUp: none of these is answered soon, so a lost sample could be retransmitted only
    // while it is among the writer's last kRequestHistory.
    if (i % 16 == 15) std::this_thread::sleep_for(1ms);
  }
  // Long enough for the server to have registered them all (the refused ones come back at once).
  std::this_thread::sleep_for(1500ms);
  std::printf("refused %d of %d\n", refused.load(), count);
  std::fflush(stdout);
  _exit(0);  // without a goodbye: the server must drop the rest by itself
}

int Batches(int domain, int ms, int depth, int size) {
  framegraph::client::ClientOptions options;
  options.domain_id = domain;
  framegraph::client::Client client(options);
  if (!client.WaitForServer(10s)) return 1;
  // One op copied `size` times: building each in place inside the loop made g++ 12's Release
  // build (-O3) report a false -Wmaybe-uninitialized on an unused alternative of the variant.
  const framegraph::core::ServiceOp lookup = framegraph::core::Request(
      framegraph::core::LookupRequest{framegraph::core::TransformQuery{"world", "base", kTimeZero, std::nullopt}});
  const std::vector<framegraph::core::ServiceOp> batch(static_cast<std::size_t>(size), lookup);
  std::atomic<bool> running{true};
  std::atomic<long> sent{0}, answered{0}, busy{0}, other_errors{0};
  std::function<void()> next;
  next = [&] {
    if (!running.load()) return;
    sent.fetch_add(1);
    client.CallAsync(batch, 10s, [&](std::vector<framegraph::core::ServiceResult> r) {
      // The server refuses work over its queue caps with "server busy" errors, one per op.
      const framegraph::core::Error* e = r.empty() ? nullptr : framegraph::core::ErrorOf(r[0]);
      if (e == nullptr) {
        answered.fetch_add(1);
      } else if (e->message.find("busy") != std::string::npos) {
        busy.fetch_add(1);
      } else {
        other_errors.fetch_add(1);
      }
      next();
    });
  };
  for (int i = 0; i < depth; ++i) next();
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  running.store(false);
  std::this_thread::sleep_for(1s);  // let the last ones land before the client goes
  std::printf("batches sent %ld: answered %ld, refused as busy %ld, other errors %ld\n", sent.load(), answered.load(),
              busy.load(), other_errors.load());
  return 0;
}

int Once(int domain) {
  framegraph::client::ClientOptions options;
  options.domain_id = domain;
  framegraph::client::Client client(options);
  return client.WaitForServer(10s) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return Usage();
  const std::string mode = argv[1];
  int domain = -1, ms = 500, depth = 64, count = -1;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const int value = std::atoi(argv[i + 1]);
    if (flag == "--domain") {
      domain = value;
    } else if (flag == "--ms") {
      ms = value;
    } else if (flag == "--depth") {
      depth = value;
    } else if (flag == "--count") {
      count = value;
    } else {
      return Usage();
    }
  }
  if (domain < 0) return Usage();
  try {
    if (mode == "flood") return Flood(domain, ms, depth);
    if (mode == "madeup") return MadeUp(domain, count < 0 ? 20000 : count);
    if (mode == "waits") return Waits(domain, count < 0 ? 1100 : count);
    if (mode == "batches") return Batches(domain, ms == 500 ? 8000 : ms, depth == 64 ? 8 : depth, count < 0 ? 4096 : count);
    if (mode == "once") return Once(domain);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-abuse-client: %s\n", e.what());
    return 1;
  }
  return Usage();
}
