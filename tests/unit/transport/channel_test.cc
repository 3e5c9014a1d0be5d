// The request/reply channel on its own: replies reach only the asking client, and a request
// sent right after start-up is answered even though the server's reply writer may not yet have
// matched the client's reader (it is parked and flushed).
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/transport/channel.h"
#include "framegraph/transport/domain.h"
#include "framegraph/testing/test_domain.h"

namespace framegraph::transport {
namespace {

// Claimed for this test process: suites running side by side never share a domain.
const dds_domainid_t kDomain = static_cast<dds_domainid_t>(testing::TestDomain());

TEST(ChannelTest, RepliesReachOnlyTheAskingClient) {
  Participant server_participant(kDomain);
  std::unique_ptr<ServerChannel> server;
  server = std::make_unique<ServerChannel>(server_participant.get(), [&](const framegraph_wire_Request& request) {
    const Guid128 client{request.header.client_hi, request.header.client_lo};
    const std::uint64_t seq = request.header.seq;
    server->Deliver(client, [&server, client, seq] {
      framegraph_wire_Reply reply{};
      reply.client_hi = client.hi;
      reply.client_lo = client.lo;
      reply.seq = seq;
      server->Write(reply);
    });
  });

  constexpr int kClients = 3;
  constexpr std::uint64_t kRequests = 200;
  struct ClientState {
    std::unique_ptr<Participant> participant;
    std::unique_ptr<ClientChannel> channel;
    std::mutex mutex;
    std::vector<std::uint64_t> seqs;
  };
  std::vector<std::unique_ptr<ClientState>> clients;
  for (int c = 0; c < kClients; ++c) {
    auto state = std::make_unique<ClientState>();
    state->participant = std::make_unique<Participant>(kDomain);
    ClientState* raw = state.get();
    state->channel = std::make_unique<ClientChannel>(state->participant->get(), [raw](const framegraph_wire_Reply& r) {
      std::lock_guard lock(raw->mutex);
      raw->seqs.push_back(r.seq);
    });
    clients.push_back(std::move(state));
  }
  for (auto& c : clients) ASSERT_TRUE(c->channel->WaitConnected(std::chrono::seconds(10)));

  std::vector<std::thread> threads;
  for (auto& c : clients) {
    threads.emplace_back([&c] {
      for (std::uint64_t s = 1; s <= kRequests; ++s) {
        framegraph_wire_Request request{};
        request.header.client_hi = c->channel->id().hi;
        request.header.client_lo = c->channel->id().lo;
        request.header.seq = s;
        // Non-blocking writer: retry while Cyclone throttles it (the server acknowledges meanwhile).
        while (!c->channel->TrySend(request)) std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    });
  }
  for (auto& t : threads) t.join();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (auto& c : clients) {
    for (;;) {
      {
        std::lock_guard lock(c->mutex);
        if (c->seqs.size() >= kRequests) break;
      }
      ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "replies missing";
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  for (auto& c : clients) {
    std::lock_guard lock(c->mutex);
    EXPECT_EQ(c->seqs.size(), kRequests);
    for (std::uint64_t s = 1; s <= kRequests; ++s) EXPECT_EQ(c->seqs[s - 1], s);
    EXPECT_EQ(c->channel->foreign_replies(), 0u);
    EXPECT_EQ(c->channel->replies(), kRequests);
  }
  clients.clear();
  server.reset();
}

}  // namespace
}  // namespace framegraph::transport
