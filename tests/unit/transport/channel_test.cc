// The request/reply channel over real DDS on loopback: replies reach only their client, client
// state exists only for clients that have shown themselves, is bounded, and goes with its client.
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/client_channel.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/server_channel.h"
#include "framegraph/transport/topics.h"

namespace framegraph::transport {
namespace {

using namespace std::chrono_literals;

// Claimed for this test process: suites running side by side never share a domain.
dds_domainid_t Domain() { return static_cast<dds_domainid_t>(testing::TestDomain()); }

/// A server channel that answers every request with no results, and records departures.
struct EchoServer {
  explicit EchoServer(ServerChannel::Options options = {}) : participant(Domain()) {
    channel = std::make_unique<ServerChannel>(
        participant.get(), options,
        [this](IncomingRequest&& request) {
          {
            std::lock_guard lock(mutex);
            std::string source;
            if (!request.ops.empty() && request.ops.front()) {
              if (const auto* r = std::get_if<core::Request>(&*request.ops.front())) {
                if (const auto* lookup = std::get_if<core::LookupRequest>(r)) source = lookup->query.source;
              }
            }
            log.push_back(Handled{request.seq, request.declared_ops, std::this_thread::get_id(), source});
          }
          handled.fetch_add(1);
          channel->Reply(request.client, request.seq, {});
        },
        [this](const Guid128& client) {
          std::lock_guard lock(mutex);
          gone.insert(ToString(client));
        });
  }
  // The channel first: its owner thread calls the handlers above (on_gone inserts into `gone`)
  // until it is stopped, and members die in reverse order (`gone` was freed under it: ASan).
  ~EchoServer() { channel.reset(); }
  Participant participant;
  std::unique_ptr<ServerChannel> channel;
  std::atomic<int> handled{0};
  std::mutex mutex;
  std::set<std::string> gone;
  /// Every request handled, in the order the handler saw them, and the thread it ran on.
  struct Handled {
    std::uint64_t seq;
    std::uint32_t ops;
    std::thread::id thread;
    std::string first_lookup_source;  // of the first op, when it is a lookup
  };
  std::vector<Handled> log;
};

/// A client channel on its own participant, recording the sequence numbers it got back.
struct EchoClient {
  EchoClient()
      : participant(std::make_unique<Participant>(Domain())),
        channel(std::make_unique<ClientChannel>(participant->get(), [this](const framegraph_wire_Reply& r) {
          std::lock_guard lock(mutex);
          seqs.push_back(r.seq);
        })) {}
  void Send(std::uint64_t seq, Guid128 as) {
    framegraph_wire_Request request{};
    request.header.client_hi = as.hi;
    request.header.client_lo = as.lo;
    request.header.seq = seq;
    // Non-blocking writer: retry while Cyclone throttles it (the server acknowledges meanwhile).
    while (!channel->TrySend(request)) std::this_thread::sleep_for(100us);
  }
  void Send(std::uint64_t seq) { Send(seq, channel->id()); }
  /// A request of `ops`, as this client.
  void SendOpsOf(std::uint64_t seq, std::vector<framegraph_wire_Op>& ops) {
    framegraph_wire_Request request{};
    request.header.client_hi = channel->id().hi;
    request.header.client_lo = channel->id().lo;
    request.header.seq = seq;
    const auto n = static_cast<std::uint32_t>(ops.size());
    request.ops._buffer = ops.data();
    request.ops._length = n;
    request.ops._maximum = n;
    request.ops._release = false;
    while (!channel->TrySend(request)) std::this_thread::sleep_for(100us);
  }
  /// A request of `n` convert ops (about 50 serialized bytes each; the echo server decodes but
  /// does not run them).
  void SendOps(std::uint64_t seq, std::uint32_t n) {
    std::vector<framegraph_wire_Op> ops(n);
    for (auto& op : ops) {
      op._d = 7;  // convert
      op._u.convert.euler_sequence = const_cast<char*>("");
    }
    SendOpsOf(seq, ops);
  }
  /// A request of `n` lookups of `source` in "world".
  void SendLookups(std::uint64_t seq, std::uint32_t n, const char* source) {
    std::vector<framegraph_wire_Op> ops(n);
    for (auto& op : ops) {
      op._d = 2;  // lookup
      op._u.lookup.target = const_cast<char*>("world");
      op._u.lookup.source = const_cast<char*>(source);
    }
    SendOpsOf(seq, ops);
  }
  std::size_t received() {
    std::lock_guard lock(mutex);
    return seqs.size();
  }
  bool WaitReplies(std::size_t n, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (received() < n) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }
  std::unique_ptr<Participant> participant;
  std::mutex mutex;
  std::vector<std::uint64_t> seqs;
  std::unique_ptr<ClientChannel> channel;
};

template <typename Pred>
bool Eventually(Pred pred, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

TEST(ChannelTest, RepliesReachOnlyTheAskingClient) {
  EchoServer server;
  constexpr int kClients = 3;
  constexpr std::uint64_t kRequests = 200;
  std::vector<std::unique_ptr<EchoClient>> clients;
  for (int c = 0; c < kClients; ++c) clients.push_back(std::make_unique<EchoClient>());
  for (auto& c : clients) ASSERT_TRUE(c->channel->WaitConnected(10s));

  std::vector<std::thread> threads;
  for (auto& c : clients) {
    threads.emplace_back([&c] {
      // At most kRequestHistory unanswered, the request writer's KEEP_LAST depth: past that, a
      // request lost on the wire may already have left the history and is never retransmitted
      // (transport/src/topics.cc). 200 unpaced sends did lose some on a loaded machine.
      for (std::uint64_t s = 1; s <= kRequests; ++s) {
        const auto deadline = std::chrono::steady_clock::now() + 10s;
        while (s > c->received() + static_cast<std::uint64_t>(kRequestHistory) &&
               std::chrono::steady_clock::now() < deadline) {
          std::this_thread::sleep_for(100us);
        }
        c->Send(s);
      }
    });
  }
  for (auto& t : threads) t.join();
  for (auto& c : clients) {
    ASSERT_TRUE(c->WaitReplies(kRequests, 10s))
        << "replies missing: " << c->received() << " of " << kRequests << ", server handled " << server.handled.load()
        << ", refused " << server.channel->counters().refused_requests;
  }
  for (auto& c : clients) {
    std::lock_guard lock(c->mutex);
    ASSERT_EQ(c->seqs.size(), kRequests);
    for (std::uint64_t s = 1; s <= kRequests; ++s) EXPECT_EQ(c->seqs[s - 1], s);
    EXPECT_EQ(c->channel->foreign_replies(), 0u);
    EXPECT_EQ(c->channel->replies(), kRequests);
  }
  EXPECT_EQ(server.channel->counters().clients, static_cast<std::uint64_t>(kClients));
}

// Issue 11, defect 2: made-up client ids created reply writers that were never deleted (16,400
// of them exhausted Cyclone). An id is served only once a reader with exactly that GUID exists.
TEST(ChannelTest, MadeUpClientIdsCreateNoStateAndRealClientsStillWork) {
  ServerChannel::Options options;
  options.verify_timeout = 200ms;
  options.max_unverified_requests = 256;
  EchoServer server(options);
  EchoClient liar;
  ASSERT_TRUE(liar.channel->WaitConnected(10s));
  std::mt19937_64 rng(7);
  constexpr int kMadeUp = 2000;
  const Guid128 own = liar.channel->id();
  for (int i = 0; i < kMadeUp; ++i) {
    // Half keep the liar's own GUID prefix (only the entity id is invented), half invent all.
    Guid128 id{rng(), rng()};
    if (i % 2 == 0) id = Guid128{own.hi, (own.lo & 0xFFFFFFFF00000000ull) | (rng() & 0xFFFFFF00u) | 0x07u};
    liar.Send(static_cast<std::uint64_t>(i + 1), id);
  }
  ASSERT_TRUE(Eventually([&] { return server.channel->counters().refused_requests >= kMadeUp; }, 10s))
      << "refused " << server.channel->counters().refused_requests;
  const ServerChannel::Counters c = server.channel->counters();
  EXPECT_EQ(c.clients, 0u) << "a made-up id got reply state";
  EXPECT_EQ(c.unverified, 0u);
  EXPECT_EQ(server.handled.load(), 0);
  EXPECT_EQ(liar.received(), 0u);

  // The liar's own id, and a fresh client, are served as usual.
  liar.Send(1);
  EchoClient honest;
  ASSERT_TRUE(honest.channel->WaitConnected(10s));
  honest.Send(1);
  EXPECT_TRUE(liar.WaitReplies(1, 10s));
  EXPECT_TRUE(honest.WaitReplies(1, 10s));
  EXPECT_EQ(server.channel->counters().clients, 2u);
}

// Issue 11, defect 3: with 8 reply readers in partition "*" the server looked only at the first 8
// matched readers of a client's writer and never saw the client's own.
TEST(ChannelTest, WildcardReplyReadersDoNotLockClientsOut) {
  EchoServer server;
  Participant snoop(Domain());
  Entity topic = CreateTopic(snoop.get(), &framegraph_wire_Reply_desc, kReplyTopic);
  Entity subscriber(dds_create_subscriber(snoop.get(), Qos().Partition("*").get(), nullptr), "dds_create_subscriber");
  std::vector<Entity> wildcard;
  for (int i = 0; i < 20; ++i) {
    wildcard.emplace_back(dds_create_reader(subscriber.get(), topic.get(), ReplyReaderQos().get(), nullptr),
                          "dds_create_reader(wildcard)");
  }
  std::vector<std::unique_ptr<EchoClient>> clients;
  for (int c = 0; c < 8; ++c) clients.push_back(std::make_unique<EchoClient>());
  for (auto& c : clients) ASSERT_TRUE(c->channel->WaitConnected(10s));
  for (auto& c : clients) c->Send(1);
  for (std::size_t i = 0; i < clients.size(); ++i) EXPECT_TRUE(clients[i]->WaitReplies(1, 10s)) << "client " << i;
}

// Big requests are decoded on the channel's decoder thread, not the receive thread, and a client's
// small requests sent behind its big ones still reach the handler after them, in order.
TEST(ChannelTest, BigRequestsAreDecodedOffTheReceiveThreadAndKeepTheirClientsOrder) {
  EchoServer server;
  EchoClient client;
  ASSERT_TRUE(client.channel->WaitConnected(10s));
  // A small request alone first: decoded on the receive thread.
  client.Send(1);
  ASSERT_TRUE(client.WaitReplies(1, 10s));
  // Then big (512 ops, ~25 kB) and small (0 ops) requests interleaved, sent without waiting.
  constexpr std::uint64_t kRequests = 40;
  for (std::uint64_t s = 2; s <= kRequests; ++s) {
    if (s % 2 == 0) {
      client.SendOps(s, 512);
    } else {
      client.Send(s);
    }
  }
  ASSERT_TRUE(client.WaitReplies(kRequests, 20s)) << client.received() << " replies";
  std::lock_guard lock(server.mutex);
  ASSERT_EQ(server.log.size(), kRequests);
  std::set<std::thread::id> big_threads;
  for (std::uint64_t s = 1; s <= kRequests; ++s) {
    EXPECT_EQ(server.log[s - 1].seq, s) << "handled out of order";
    if (server.log[s - 1].ops == 512) big_threads.insert(server.log[s - 1].thread);
  }
  ASSERT_EQ(big_threads.size(), 1u) << "every big request on the one decoder thread";
  EXPECT_NE(*big_threads.begin(), server.log[0].thread) << "the lone small request was decoded inline";
  EXPECT_EQ(server.channel->counters().refused_requests, 0u);
}

// Requests of a few lookups are read in place from their bytes (RequestView), as Cyclone writes
// them on the wire; the handler gets the same ops. Others are deserialised by Cyclone.
TEST(ChannelTest, LookupRequestsAreReadInPlaceAndOthersDeserialised) {
  EchoServer server;
  EchoClient client;
  ASSERT_TRUE(client.channel->WaitConnected(10s));
  client.SendLookups(1, 1, "base_link");
  client.SendLookups(2, 3, "\xe5\x9c\xb0 map");
  client.SendOps(3, 2);        // converts
  client.SendLookups(4, 9, "arm");  // more ops than RequestView reads
  ASSERT_TRUE(client.WaitReplies(4, 10s)) << client.received() << " replies";
  EXPECT_EQ(server.channel->counters().read_in_place, 2u);
  // The echo replies (no results) are read in place by the client.
  EXPECT_EQ(client.channel->replies_read_in_place(), 4u);
  EXPECT_EQ(server.channel->counters().refused_requests, 0u);
  std::lock_guard lock(server.mutex);
  ASSERT_EQ(server.log.size(), 4u);
  EXPECT_EQ(server.log[0].first_lookup_source, "base_link");
  EXPECT_EQ(server.log[0].ops, 1u);
  EXPECT_EQ(server.log[1].first_lookup_source, "\xe5\x9c\xb0 map");
  EXPECT_EQ(server.log[1].ops, 3u);
  EXPECT_EQ(server.log[2].ops, 2u);
  EXPECT_EQ(server.log[3].first_lookup_source, "arm");
  EXPECT_EQ(server.log[3].ops, 9u);
}

// The decoder's queue is bounded: a big request that does not fit is refused, not kept.
TEST(ChannelTest, BigRequestsBeyondTheDecoderBoundAreRefused) {
  ServerChannel::Options options;
  options.max_deferred_bytes = 1000;  // below one 512-op request
  EchoServer server(options);
  EchoClient client;
  ASSERT_TRUE(client.channel->WaitConnected(10s));
  client.SendOps(1, 512);
  client.Send(2);
  ASSERT_TRUE(client.WaitReplies(1, 10s));
  ASSERT_TRUE(Eventually([&] { return server.channel->counters().refused_requests == 1; }, 10s));
  std::lock_guard lock(client.mutex);
  EXPECT_EQ(client.seqs, (std::vector<std::uint64_t>{2}));
}

// A client's state goes when its reply reader does; a late reply to it is dropped, not a reason
// to create a writer again.
TEST(ChannelTest, AClientsStateGoesWithItAndLateRepliesAreDropped) {
  EchoServer server;
  auto client = std::make_unique<EchoClient>();
  ASSERT_TRUE(client->channel->WaitConnected(10s));
  client->Send(1);
  ASSERT_TRUE(client->WaitReplies(1, 10s));
  const Guid128 id = client->channel->id();
  ASSERT_EQ(server.channel->counters().clients, 1u);
  client.reset();
  ASSERT_TRUE(Eventually([&] { return server.channel->counters().clients == 0; }, 15s));
  {
    std::lock_guard lock(server.mutex);
    EXPECT_EQ(server.gone.count(ToString(id)), 1u);
  }
  const std::uint64_t dropped = server.channel->counters().dropped_replies;
  server.channel->Reply(id, 99, {});
  EXPECT_EQ(server.channel->counters().dropped_replies, dropped + 1);
  EXPECT_EQ(server.channel->counters().clients, 0u);
}

// Over max_clients, idle clients are evicted to make room: state stays bounded and every client
// that asks is still answered (an evicted one is re-admitted when it asks again).
TEST(ChannelTest, ClientStateIsCappedByEvictingIdleClients) {
  ServerChannel::Options options;
  options.max_clients = 3;
  EchoServer server(options);
  std::vector<std::unique_ptr<EchoClient>> clients;
  for (int c = 0; c < 6; ++c) clients.push_back(std::make_unique<EchoClient>());
  for (auto& c : clients) ASSERT_TRUE(c->channel->WaitConnected(10s));
  for (std::size_t i = 0; i < clients.size(); ++i) {
    clients[i]->Send(1);
    ASSERT_TRUE(clients[i]->WaitReplies(1, 10s)) << "client " << i;
    EXPECT_LE(server.channel->counters().clients, 3u);
  }
  clients.front()->Send(2);  // evicted by now: admitted again
  EXPECT_TRUE(clients.front()->WaitReplies(2, 10s));
  EXPECT_LE(server.channel->counters().clients, 3u);
  EXPECT_GE(server.channel->counters().evicted_clients, 3u);
}


/// A raw reply writer in `partition`, as a server (or a forger) would have.
struct RawReplyWriter {
  explicit RawReplyWriter(const std::string& partition) : participant(Domain()) {
    topic = CreateTopic(participant.get(), &framegraph_wire_Reply_desc, kReplyTopic);
    publisher = Entity(dds_create_publisher(participant.get(), Qos().Partition(partition.c_str()).get(), nullptr),
                       "dds_create_publisher(reply)");
    Open();
  }
  void Open() {
    writer = Entity(dds_create_writer(publisher.get(), topic.get(), ReplyWriterQos().get(), nullptr),
                    "dds_create_writer(reply)");
  }
  bool WaitMatched(std::chrono::seconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    dds_publication_matched_status_t matched{};
    while (dds_get_publication_matched_status(writer.get(), &matched) >= 0 && matched.current_count == 0) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }
  void Write(Guid128 key, std::uint64_t seq) const {
    framegraph_wire_Reply reply{};
    reply.client_hi = key.hi;
    reply.client_lo = key.lo;
    reply.seq = seq;
    CheckDds(dds_write(writer.get(), &reply), "dds_write(reply)");
  }
  Participant participant;
  Entity topic;
  Entity publisher;
  Entity writer;
};

// The reply filter judges by instance handle (ClientChannel's constructor): replies keyed for
// others are kept out of the cache (none is ever taken), and its own replies pass again after its
// instance was made anew (all of its writers gone: a server restart), when Cyclone gives its key
// a new handle.
TEST(ChannelTest, ReplyFilterRefusesOtherKeysByHandleAndPassesItsOwnAfterARestart) {
  EchoClient client;
  const Guid128 self = client.channel->id();
  RawReplyWriter raw(ReplyPartition(self));
  ASSERT_TRUE(raw.WaitMatched(10s));

  // Made-up keys in this client's partition (ReplyPartition hashes the GUID prefix only, so keys
  // that differ in the entity id land here), then a reply of its own to know they have all arrived.
  constexpr int kMadeUp = 300;
  for (int i = 1; i <= kMadeUp; ++i) raw.Write({self.hi, self.lo ^ static_cast<std::uint64_t>(i)}, 1);
  raw.Write(self, 7);
  ASSERT_TRUE(client.WaitReplies(1, 10s)) << "its own reply was refused";
  EXPECT_EQ(client.channel->foreign_replies(), 0u) << "another key's reply entered the reader's cache";
  EXPECT_EQ(client.channel->replies_refused(), static_cast<std::uint64_t>(kMadeUp));

  // One bucket-mate replying many times: each refused (its key gets a new handle each time, as
  // nothing in the client holds it), none taken.
  const Guid128 mate{self.hi, self.lo ^ 0x4000};
  for (int i = 0; i < 50; ++i) raw.Write(mate, static_cast<std::uint64_t>(i));
  raw.Write(self, 8);
  ASSERT_TRUE(client.WaitReplies(2, 10s));
  EXPECT_EQ(client.channel->replies_refused(), static_cast<std::uint64_t>(kMadeUp) + 50);
  EXPECT_EQ(client.channel->foreign_replies(), 0u);

  // Its writer goes: the client's instance loses its last writer and, once taken, goes too, and
  // with it Cyclone's handle for the key (nothing else in this process holds the key: the
  // client's key reader never has an instance). A new writer's reply gets a new handle.
  framegraph_wire_Reply key{};
  key.client_hi = self.hi;
  key.client_lo = self.lo;
  const dds_instance_handle_t before = dds_lookup_instance(raw.writer.get(), &key);
  ASSERT_NE(before, DDS_HANDLE_NIL);
  raw.writer.reset();
  raw.Open();
  ASSERT_TRUE(raw.WaitMatched(10s));
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (dds_lookup_instance(raw.writer.get(), &key) != DDS_HANDLE_NIL && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_EQ(dds_lookup_instance(raw.writer.get(), &key), DDS_HANDLE_NIL) << "the client's instance outlived its writer";
  raw.Write(self, 9);
  EXPECT_TRUE(client.WaitReplies(3, 10s)) << "its own reply was refused under its key's new handle";
  const dds_instance_handle_t after = dds_lookup_instance(raw.writer.get(), &key);
  EXPECT_NE(after, before) << "the key kept its handle, so this did not test learning it anew";
  EXPECT_EQ(client.channel->foreign_replies(), 0u);
}

}  // namespace
}  // namespace framegraph::transport
