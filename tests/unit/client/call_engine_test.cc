// The client's call engine against a scripted server in this process (transport::ServerChannel on
// loopback, this test process's own domain): replies are checked against their ops, the wire's
// limits are enforced per op before sending, a server that cannot be reached is named with the
// likely causes, and a synchronous call from a completion is refused instead of stalling.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <chrono>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/client.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/server_channel.h"
#include "framegraph/transport/topics.h"

namespace framegraph::client {
namespace {

using namespace std::chrono_literals;
using core::ErrorCode;
using core::ServiceOp;
using core::ServiceResult;

int Domain() { return testing::TestDomain(); }

ClientOptions Options() {
  ClientOptions o;
  o.domain_id = Domain();
  return o;
}

/// The code of an error result; nullopt for a success.
std::optional<ErrorCode> CodeOf(const ServiceResult& r) {
  const core::Error* e = core::ErrorOf(r);
  return e == nullptr ? std::nullopt : std::optional<ErrorCode>(e->code);
}

std::string Message(const ServiceResult& r) {
  const core::Error* e = core::ErrorOf(r);
  return e == nullptr ? "(no error)" : std::string(core::ToString(e->code)) + ": " + e->message;
}

/// The decoded ops of `request` (an op that could not be decoded is left out); nullopt for a ping,
/// which this answers with a pong at once (the client's probe needs it).
std::optional<std::vector<ServiceOp>> OpsOrPong(transport::ServerChannel& channel, transport::IncomingRequest& request) {
  std::vector<ServiceOp> ops;
  for (auto& op : request.ops) {
    if (op) ops.push_back(std::move(*op));
  }
  if (ops.size() == 1 && std::holds_alternative<core::PingOp>(ops.front())) {
    channel.Reply(request.client, request.seq, {ServiceResult(core::PongResult{})});
    return std::nullopt;
  }
  return ops;
}

/// A server that answers pings with a pong and every other request as `answer` says, given the
/// request's decoded ops. It does not know the ops' meaning: it is whatever a buggy or confused
/// server could be.
class ScriptedServer {
 public:
  using Answer = std::function<std::vector<ServiceResult>(const std::vector<ServiceOp>& ops)>;

  explicit ScriptedServer(Answer answer) : participant_(static_cast<dds_domainid_t>(Domain())), answer_(std::move(answer)) {
    channel_ = std::make_unique<transport::ServerChannel>(
        participant_.get(), transport::ServerChannel::Options{},
        [this](transport::IncomingRequest&& request) {
          std::optional<std::vector<ServiceOp>> ops = OpsOrPong(*channel_, request);
          if (!ops) return;
          requests_.fetch_add(1);
          {
            std::lock_guard lock(mutex_);
            last_ops_ = *ops;
          }
          channel_->Reply(request.client, request.seq, answer_(*ops));
        },
        [](const transport::Guid128&) {});
  }
  ~ScriptedServer() { channel_.reset(); }

  int requests() const { return requests_.load(); }
  std::vector<ServiceOp> last_ops() {
    std::lock_guard lock(mutex_);
    return last_ops_;
  }

 private:
  transport::Participant participant_;
  Answer answer_;
  std::atomic<int> requests_{0};
  std::mutex mutex_;
  std::vector<ServiceOp> last_ops_;
  std::unique_ptr<transport::ServerChannel> channel_;
};

core::LookupReply SomeLookupReply() {
  core::LookupReply reply;
  reply.transform.stamp = core::FromSeconds(1);
  return reply;
}

ServiceOp LookupOp(const std::string& source, core::TimePoint time = core::kTimeZero) {
  return core::Request(core::LookupRequest{core::TransformQuery{"world", source, time, std::nullopt}});
}

// The same script answers a lookup well and badly: only the bad answers are refused.
TEST(CallEngineTest, ResultsThatDoNotAnswerTheirOpsAreRefused) {
  ScriptedServer server([](const std::vector<ServiceOp>& ops) {
    std::vector<ServiceResult> out;
    const auto& q = std::get<core::LookupRequest>(std::get<core::Request>(ops.front())).query;
    if (q.source == "good") out.emplace_back(core::Reply(SomeLookupReply()));
    if (q.source == "stats") out.emplace_back(core::StatsResult{});         // another op's result
    if (q.source == "frames") out.emplace_back(core::Reply(core::FramesReply{}));  // another request's
    if (q.source == "two") out.assign(2, ServiceResult(core::Reply(SomeLookupReply())));  // too many
    if (q.source == "none") {
    }  // too few
    if (q.source == "error") out.emplace_back(core::Reply(core::InvalidArgument("scripted")));
    return out;
  });
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));

  auto good = client.Call({LookupOp("good")}, 2s);
  ASSERT_EQ(good.size(), 1u);
  EXPECT_FALSE(core::IsError(good[0])) << Message(good[0]);
  EXPECT_EQ(client.mismatched_replies(), 0u);

  for (const char* wrong : {"stats", "frames"}) {
    auto r = client.Call({LookupOp(wrong)}, 2s);
    ASSERT_EQ(r.size(), 1u) << wrong;
    ASSERT_TRUE(core::IsError(r[0])) << wrong << " was taken as an answer";
    EXPECT_EQ(CodeOf(r[0]), ErrorCode::kParse) << wrong;
    EXPECT_NE(Message(r[0]).find("does not answer it"), std::string::npos) << Message(r[0]);
    EXPECT_NE(Message(r[0]).find("lookup"), std::string::npos) << Message(r[0]);
  }
  // Typed calls see the same: a kParse error, never a default-constructed transform.
  auto typed = client.Lookup("world", "stats", core::kTimeZero, 2s);
  ASSERT_FALSE(typed.ok());
  EXPECT_EQ(typed.error().code, ErrorCode::kParse);

  for (const char* count : {"two", "none"}) {
    auto r = client.Call({LookupOp(count)}, 2s);
    ASSERT_EQ(r.size(), 1u) << count;  // one result per op, whatever the reply held
    ASSERT_TRUE(core::IsError(r[0])) << count;
    EXPECT_EQ(CodeOf(r[0]), ErrorCode::kParse);
    EXPECT_NE(Message(r[0]).find(" results for 1 ops"), std::string::npos) << Message(r[0]);
  }
  // An error answers any op.
  auto error = client.Call({LookupOp("error")}, 2s);
  ASSERT_EQ(error.size(), 1u);
  EXPECT_EQ(Message(error[0]), "INVALID_ARGUMENT: scripted");
  EXPECT_EQ(client.mismatched_replies(), 5u);
  EXPECT_EQ(client.late_replies(), 0u);
}

// A batch answered with one error (the server refusing the request as a whole) gives every op
// that error; a batch answered in full is checked op by op.
TEST(CallEngineTest, BatchRepliesAreCheckedPerOpAndAWholeRequestErrorReachesEveryOp) {
  ScriptedServer server([](const std::vector<ServiceOp>& ops) {
    std::vector<ServiceResult> out;
    if (ops.size() == 3) return std::vector<ServiceResult>{ServiceResult(core::Reply(core::InvalidArgument("busy")))};
    for (std::size_t i = 0; i < ops.size(); ++i) {
      // Every second one answered as if it were a frames request.
      out.emplace_back(core::Reply(i % 2 == 0 ? core::Reply(SomeLookupReply()) : core::Reply(core::FramesReply{})));
    }
    return out;
  });
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  auto whole = client.Call({LookupOp("a"), LookupOp("b"), LookupOp("c")}, 2s);
  ASSERT_EQ(whole.size(), 3u);
  for (const auto& r : whole) EXPECT_EQ(Message(r), "INVALID_ARGUMENT: busy");

  auto mixed = client.Call({LookupOp("a"), LookupOp("b"), LookupOp("c"), LookupOp("d")}, 2s);
  ASSERT_EQ(mixed.size(), 4u);
  EXPECT_FALSE(core::IsError(mixed[0])) << Message(mixed[0]);
  EXPECT_EQ(CodeOf(mixed[1]), ErrorCode::kParse);
  EXPECT_NE(Message(mixed[1]).find("op 1 (lookup)"), std::string::npos) << Message(mixed[1]);
  EXPECT_FALSE(core::IsError(mixed[2])) << Message(mixed[2]);
  EXPECT_EQ(CodeOf(mixed[3]), ErrorCode::kParse);
}

// What the wire cannot carry is refused before sending, per op and in place: the others of the
// batch are sent and answered. Nothing that does not fit reaches the server.
TEST(CallEngineTest, ValuesTheWireCannotCarryAreRefusedInPlaceBeforeSending) {
  ScriptedServer server([](const std::vector<ServiceOp>& ops) {
    return std::vector<ServiceResult>(ops.size(), ServiceResult(core::Reply(SomeLookupReply())));
  });
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  const core::TimePoint too_late = core::FromSeconds(2147483648.0);  // 2^31 s: past int32 seconds
  const std::string with_nul("ba\0se", 5);
  auto r = client.Call({LookupOp("a"), LookupOp("b", too_late), LookupOp("c"), LookupOp(with_nul)}, 2s);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_FALSE(core::IsError(r[0])) << Message(r[0]);
  ASSERT_TRUE(core::IsError(r[1]));
  EXPECT_EQ(CodeOf(r[1]), ErrorCode::kInvalidArgument);
  EXPECT_NE(Message(r[1]).find("does not fit the DDS wire"), std::string::npos) << Message(r[1]);
  EXPECT_FALSE(core::IsError(r[2])) << Message(r[2]);
  ASSERT_TRUE(core::IsError(r[3]));
  EXPECT_NE(Message(r[3]).find("NUL"), std::string::npos) << Message(r[3]);
  // The server saw exactly the two that fit, in order.
  const std::vector<ServiceOp> seen = server.last_ops();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(std::get<core::LookupRequest>(std::get<core::Request>(seen[0])).query.source, "a");
  EXPECT_EQ(std::get<core::LookupRequest>(std::get<core::Request>(seen[1])).query.source, "c");

  // A call of nothing but refused ops sends nothing, and an async one completes elsewhere.
  const int before = server.requests();
  std::promise<std::pair<std::vector<ServiceResult>, std::thread::id>> refused;
  client.CallAsync({LookupOp("b", too_late)}, 2s, [&](std::vector<ServiceResult> results) {
    refused.set_value({std::move(results), std::this_thread::get_id()});
  });
  auto [results, thread] = refused.get_future().get();
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(CodeOf(results[0]), ErrorCode::kInvalidArgument);
  EXPECT_NE(thread, std::this_thread::get_id());
  EXPECT_EQ(server.requests(), before);
}

// Deliverable: a client that cannot reach a server says so and names the likely causes.
TEST(CallEngineTest, NoServerFailsNamingTheLikelyCauses) {
  Client client(Options());  // nothing serves this domain
  const auto start = std::chrono::steady_clock::now();
  core::Status s = client.Ping(300ms);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 300ms);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kTimeout);
  const std::string& m = s.error().message;
  EXPECT_NE(m.find("no framegraph server found on DDS domain " + std::to_string(Domain())), std::string::npos) << m;
  EXPECT_NE(m.find("Likely causes"), std::string::npos) << m;
  EXPECT_NE(m.find("--domain"), std::string::npos) << m;
  EXPECT_NE(m.find("if the server runs with DDS Security, this participant may lack a valid identity/permissions"),
            std::string::npos)
      << m;
  // The async path says the same, at its deadline.
  auto r = client.LookupAsync("a", "b", core::kTimeZero, 200ms).get();
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("Likely causes"), std::string::npos) << r.error().message;
}

// A synchronous call from a completion would wait for the thread it blocks (the one delivering
// replies): it is refused at once, and the completion can go on with an async call.
TEST(CallEngineTest, ASynchronousCallFromACompletionIsRefused) {
  ScriptedServer server([](const std::vector<ServiceOp>& ops) {
    return std::vector<ServiceResult>(ops.size(), ServiceResult(core::Reply(SomeLookupReply())));
  });
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  std::promise<std::pair<std::string, std::chrono::steady_clock::duration>> inner;
  client.CallAsync({LookupOp("a")}, 2s, [&](std::vector<ServiceResult>) {
    const auto start = std::chrono::steady_clock::now();
    auto r = client.Call({LookupOp("b")}, 2s);
    inner.set_value({Message(r.front()), std::chrono::steady_clock::now() - start});
  });
  auto [message, took] = inner.get_future().get();
  EXPECT_NE(message.find("INVALID_ARGUMENT: a synchronous call from a completion callback"), std::string::npos)
      << message;
  EXPECT_LT(took, 1s);  // refused, not timed out
}

/// A server that holds every request (pings are answered at once) and, while `answering`, replies
/// to what it holds every 2 ms, each lookup of source "n<i>" with stamp i s. It counts how many
/// requests it holds unanswered at once: never more than the client has in flight.
class HoldingServer {
 public:
  explicit HoldingServer(bool answering) : participant_(static_cast<dds_domainid_t>(Domain())), answering_(answering) {
    channel_ = std::make_unique<transport::ServerChannel>(
        participant_.get(), transport::ServerChannel::Options{},
        [this](transport::IncomingRequest&& request) {
          std::optional<std::vector<ServiceOp>> ops = OpsOrPong(*channel_, request);
          if (!ops) return;
          std::lock_guard lock(mutex_);
          held_.push_back(Held{request.client, request.seq, std::move(*ops)});
          ++received_;
          max_held_ = std::max(max_held_, held_.size());
        },
        [](const transport::Guid128&) {});
    replier_ = std::thread([this] {
      while (!stop_.load()) {
        std::this_thread::sleep_for(2ms);
        if (!answering_) continue;
        std::vector<Held> now;
        {
          std::lock_guard lock(mutex_);
          now.swap(held_);
        }
        for (const Held& h : now) {
          const auto& q = std::get<core::LookupRequest>(std::get<core::Request>(h.ops.front())).query;
          core::LookupReply reply;
          reply.transform.stamp = core::FromSeconds(std::stod(q.source.substr(1)));
          channel_->Reply(h.client, h.seq, {ServiceResult(core::Reply(reply))});
        }
      }
    });
  }
  ~HoldingServer() {
    stop_.store(true);
    replier_.join();
    channel_.reset();
  }
  std::size_t max_held() {
    std::lock_guard lock(mutex_);
    return max_held_;
  }
  std::size_t received() {
    std::lock_guard lock(mutex_);
    return received_;
  }

 private:
  struct Held {
    transport::Guid128 client;
    std::uint64_t seq;
    std::vector<ServiceOp> ops;
  };
  transport::Participant participant_;
  const bool answering_;
  std::mutex mutex_;
  std::vector<Held> held_;
  std::size_t max_held_ = 0;
  std::size_t received_ = 0;
  std::atomic<bool> stop_{false};
  std::unique_ptr<transport::ServerChannel> channel_;
  std::thread replier_;
};

// Issue 11: a replica never has more of one client's calls unanswered than the request writer's
// history holds (kRequestHistory), however many the client starts at once: the rest wait in the
// client and go out as replies come back, and every call gets its own answer.
TEST(CallEngineTest, CallsBeyondTheWindowWaitAndEveryOneIsAnswered) {
  HoldingServer server(/*answering=*/true);
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  constexpr int kCalls = 500;
  std::mutex mutex;
  std::vector<std::optional<core::TimePoint>> stamps(kCalls);
  std::vector<std::string> errors;
  std::atomic<int> done{0};
  for (int i = 0; i < kCalls; ++i) {
    client.LookupAsync("world", core::StrCat("n", std::to_string(i)), core::kTimeZero, 10s, [&, i](Client::StampedResult r) {
      std::lock_guard lock(mutex);
      if (r.ok()) {
        stamps[static_cast<std::size_t>(i)] = r->stamp;
      } else {
        errors.push_back(r.error().message);
      }
      done.fetch_add(1);
    });
  }
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (done.load() < kCalls && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(5ms);
  ASSERT_EQ(done.load(), kCalls);
  std::lock_guard lock(mutex);
  EXPECT_TRUE(errors.empty()) << errors.size() << " errors, the first: " << errors.front();
  int correct = 0;
  for (int i = 0; i < kCalls; ++i) correct += stamps[static_cast<std::size_t>(i)] == core::FromSeconds(i) ? 1 : 0;
  EXPECT_EQ(correct, kCalls);
  EXPECT_EQ(server.received(), static_cast<std::size_t>(kCalls));
  // The server held at most a window's worth at once, and did hold that many: the window, not
  // the server's pace, is what kept the rest back.
  std::printf("500 calls at once: the server held at most %zu unanswered\n", server.max_held());
  EXPECT_LE(server.max_held(), static_cast<std::size_t>(transport::kRequestHistory));
  EXPECT_GE(server.max_held(), static_cast<std::size_t>(transport::kRequestHistory / 2));
}

/// A replica that answers every other lookup at once, inside the listener (so, for a client in
/// this process, before the client's write has returned: local delivery runs in the writer's
/// thread) and the rest from its own thread 0.2 ms later (after the write has returned).
class HalfDeferringServer {
 public:
  HalfDeferringServer() : participant_(static_cast<dds_domainid_t>(Domain())) {
    channel_ = std::make_unique<transport::ServerChannel>(
        participant_.get(), transport::ServerChannel::Options{},
        [this](transport::IncomingRequest&& request) {
          std::optional<std::vector<ServiceOp>> ops = OpsOrPong(*channel_, request);
          if (!ops) return;
          if (turn_.fetch_add(1) % 2 == 0) {
            channel_->Reply(request.client, request.seq, Answers(ops->size()));
            return;
          }
          std::lock_guard lock(mutex_);
          held_.push_back(Held{request.client, request.seq, ops->size()});
        },
        [](const transport::Guid128&) {});
    replier_ = std::thread([this] {
      while (!stop_.load()) {
        std::this_thread::sleep_for(200us);
        std::vector<Held> now;
        {
          std::lock_guard lock(mutex_);
          now.swap(held_);
        }
        for (const Held& h : now) channel_->Reply(h.client, h.seq, Answers(h.n));
      }
    });
  }
  ~HalfDeferringServer() {
    stop_.store(true);
    replier_.join();
    channel_.reset();
  }

 private:
  struct Held {
    transport::Guid128 client;
    std::uint64_t seq;
    std::size_t n;
  };
  static std::vector<ServiceResult> Answers(std::size_t n) {
    return std::vector<ServiceResult>(n, ServiceResult(core::Reply(SomeLookupReply())));
  }
  transport::Participant participant_;
  std::atomic<unsigned> turn_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<Held> held_;
  std::unique_ptr<transport::ServerChannel> channel_;
  std::thread replier_;
};

// Hedged calls from several threads at once against two replicas, each answering some calls
// before the client's first write has returned and some after: whatever places a call took in
// the two windows are given back all the same. A place kept by an answered call never comes back,
// and after 62 of them that replica can take no more calls (a CI run lost its hedges that way;
// then every call that failed over to the replica waited out its deadline).
TEST(CallEngineTest, HedgedCallsGiveBackEveryPlaceTheyTook) {
  HalfDeferringServer a, b;
  ClientOptions o = Options();
  o.hedge = true;
  Client client(o);
  ASSERT_TRUE(client.WaitForServer(10s));
  for (int i = 0; i < 500 && client.replicas().size() < 2; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(client.replicas().size(), 2u);
  constexpr int kThreads = 4, kCallsEach = 400;
  std::atomic<int> errors{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < kCallsEach; ++i) {
        if (!client.Lookup("world", "base", core::kTimeZero, 5s).ok()) errors.fetch_add(1);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  std::printf("%d hedged calls: %llu hedged, %d places still held\n", kThreads * kCallsEach,
              static_cast<unsigned long long>(client.hedged()), client.requests_in_flight());
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(client.requests_in_flight(), 0) << "answered calls kept places in a replica's window";
  EXPECT_GT(client.hedged(), 0u);
  // Both windows are whole: a full window's worth of calls at once, twice over, all answered.
  std::atomic<int> done{0}, failed{0};
  for (int i = 0; i < 2 * transport::kRequestHistory; ++i) {
    client.LookupAsync("world", "base", core::kTimeZero, 5s, [&](Client::StampedResult r) {
      if (!r.ok()) failed.fetch_add(1);
      done.fetch_add(1);
    });
  }
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (done.load() < 2 * transport::kRequestHistory && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_EQ(done.load(), 2 * transport::kRequestHistory);
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(client.requests_in_flight(), 0);
}

// Calls waiting for the window (the server answers nothing here) still end at their own deadline,
// with a timeout.
TEST(CallEngineTest, CallsWaitingForTheWindowEndAtTheirDeadline) {
  HoldingServer server(/*answering=*/false);
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  constexpr int kCalls = 200;
  std::atomic<int> timeouts{0}, other{0};
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCalls; ++i) {
    client.LookupAsync("world", core::StrCat("n", std::to_string(i)), core::kTimeZero, 300ms, [&](Client::StampedResult r) {
      (!r.ok() && r.error().code == ErrorCode::kTimeout ? timeouts : other).fetch_add(1);
    });
  }
  while (timeouts.load() + other.load() < kCalls && std::chrono::steady_clock::now() < start + 5s) {
    std::this_thread::sleep_for(5ms);
  }
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(timeouts.load(), kCalls);
  EXPECT_EQ(other.load(), 0);
  EXPECT_LT(took, 2s);  // each at its own 300 ms deadline, not one window after another
}

}  // namespace
}  // namespace framegraph::client
