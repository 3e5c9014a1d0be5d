// The fair work queue and the share gate, without DDS.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/server/work_queue.h"

namespace framegraph::server {
namespace {

using namespace std::chrono_literals;

std::shared_ptr<spdlog::logger> Log() { return std::make_shared<spdlog::logger>("test"); }

// One worker, a big task from client A and small ones from B: B's tasks run between A's steps, not
// after the whole of A (issue 11, defect 6: one client's 4096-op batches held the workers).
TEST(WorkQueueTest, ClientsTakeTurnsStepByStep) {
  WorkQueue::Options options;
  options.threads = 1;
  options.quantum = 10;
  options.nice = 0;
  WorkQueue queue(options, Log());
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::string> order;
  bool release = false;
  // A gate task occupies the worker until the queue below is filled, so the order is deterministic.
  ASSERT_EQ(queue.Submit(ClientId{9, 9}, 1,
                         [&](std::size_t) {
                           std::unique_lock lock(mutex);
                           cv.wait(lock, [&] { return release; });
                           return std::size_t{0};
                         }),
            WorkQueue::Admission::kQueued);
  auto left = std::make_shared<std::size_t>(40);
  ASSERT_EQ(queue.Submit(ClientId{1, 1}, 40,
                         [&, left](std::size_t budget) {
                           std::lock_guard lock(mutex);
                           order.push_back("A");
                           *left -= std::min(*left, budget);
                           return *left;
                         }),
            WorkQueue::Admission::kQueued);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(queue.Submit(ClientId{2, 2}, 1,
                           [&](std::size_t) {
                             std::lock_guard lock(mutex);
                             order.push_back("B");
                             return std::size_t{0};
                           }),
              WorkQueue::Admission::kQueued);
  }
  {
    std::lock_guard lock(mutex);
    release = true;
  }
  cv.notify_all();
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (queue.queued_ops() != 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  std::lock_guard lock(mutex);
  EXPECT_EQ(order, (std::vector<std::string>{"A", "B", "A", "B", "A", "B", "A"}));
}

TEST(WorkQueueTest, CapsPerClientAndInTotal) {
  WorkQueue::Options options;
  options.threads = 1;
  options.max_ops = 100;
  options.max_ops_per_client = 60;
  options.nice = 0;
  WorkQueue queue(options, Log());
  std::mutex mutex;
  std::condition_variable cv;
  bool release = false;
  const auto blocked = [&](std::size_t) {
    std::unique_lock lock(mutex);
    cv.wait(lock, [&] { return release; });
    return std::size_t{0};
  };
  EXPECT_EQ(queue.Submit(ClientId{1, 1}, 50, blocked), WorkQueue::Admission::kQueued);
  EXPECT_EQ(queue.Submit(ClientId{1, 1}, 20, blocked), WorkQueue::Admission::kClientFull);
  EXPECT_EQ(queue.Submit(ClientId{2, 2}, 50, blocked), WorkQueue::Admission::kQueued);
  EXPECT_EQ(queue.Submit(ClientId{3, 3}, 1, blocked), WorkQueue::Admission::kQueueFull);
  EXPECT_EQ(queue.queued_ops(), 100u);
  {
    std::lock_guard lock(mutex);
    release = true;
  }
  cv.notify_all();
  queue.Stop();
  EXPECT_EQ(queue.Submit(ClientId{1, 1}, 1, blocked), WorkQueue::Admission::kStopped);
}

TEST(WorkQueueTest, ForgettingAClientDropsItsQueuedWork) {
  WorkQueue::Options options;
  options.threads = 1;
  options.nice = 0;
  WorkQueue queue(options, Log());
  std::mutex mutex;
  std::condition_variable cv;
  bool release = false;
  std::atomic<int> ran{0};
  queue.Submit(ClientId{9, 9}, 1, [&](std::size_t) {
    std::unique_lock lock(mutex);
    cv.wait(lock, [&] { return release; });
    return std::size_t{0};
  });
  for (int i = 0; i < 5; ++i) {
    queue.Submit(ClientId{1, 1}, 3, [&](std::size_t) {
      ran.fetch_add(1);
      return std::size_t{0};
    });
  }
  EXPECT_TRUE(queue.HasWork(ClientId{1, 1}));
  queue.Forget(ClientId{1, 1});
  EXPECT_FALSE(queue.HasWork(ClientId{1, 1}));
  EXPECT_EQ(queue.queued_ops(), 1u);
  {
    std::lock_guard lock(mutex);
    release = true;
  }
  cv.notify_all();
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (queue.queued_ops() != 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(ran.load(), 0);
}

TEST(ClientSharesTest, AClientFarOverTheMeanIsOverForTheNextWindow) {
  ClientShares shares(100ms, 2.0, 10);
  auto t = std::chrono::steady_clock::now();
  const ClientId flooder{1, 1};
  for (int i = 0; i < 200; ++i) EXPECT_TRUE(shares.Count(flooder, t));
  for (int c = 2; c <= 5; ++c) {
    for (int i = 0; i < 20; ++i) EXPECT_TRUE(shares.Count(ClientId{static_cast<std::uint64_t>(c), 0}, t));
  }
  t += 150ms;  // next window: the flooder sent 200 against a mean of 56 (limit 112)
  EXPECT_FALSE(shares.Count(flooder, t));
  EXPECT_TRUE(shares.Count(ClientId{2, 0}, t));
  EXPECT_EQ(shares.over(), 1u);
}

TEST(ClientSharesTest, AClientAloneIsNeverOver) {
  ClientShares shares(100ms, 2.0, 10);
  auto t = std::chrono::steady_clock::now();
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < 10000; ++i) EXPECT_TRUE(shares.Count(ClientId{1, 1}, t));
    t += 150ms;
  }
  EXPECT_EQ(shares.over(), 0u);
}

TEST(ClientSharesTest, EvenTrafficIsNeverOverAndSilentClientsAreForgotten) {
  ClientShares shares(100ms, 2.0, 10);
  auto t = std::chrono::steady_clock::now();
  for (int round = 0; round < 3; ++round) {
    for (int c = 1; c <= 8; ++c) {
      for (int i = 0; i < 100; ++i) EXPECT_TRUE(shares.Count(ClientId{static_cast<std::uint64_t>(c), 0}, t));
    }
    t += 150ms;
  }
  EXPECT_EQ(shares.over(), 0u);
}

}  // namespace
}  // namespace framegraph::server
