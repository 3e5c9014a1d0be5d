// The client's executor (client/src/executor.h): one thread, jobs in order, timers at their time,
// a timer due sooner than the one the thread sleeps towards wakes it, Stop drains and joins.
#include "executor.h"

#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace framegraph::client::internal {
namespace {

using namespace std::chrono_literals;
using Clock = Executor::Clock;

TEST(ExecutorTest, RunsJobsInOrderOnItsOwnThread) {
  Executor executor;
  std::mutex mutex;
  std::vector<int> order;
  std::thread::id ran_on;
  std::promise<void> done;
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(executor.Post([&, i] {
      std::lock_guard lock(mutex);
      order.push_back(i);
      ran_on = std::this_thread::get_id();
      if (i == 99) done.set_value();
    }));
  }
  ASSERT_EQ(done.get_future().wait_for(5s), std::future_status::ready);
  std::lock_guard lock(mutex);
  ASSERT_EQ(order.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
  EXPECT_NE(ran_on, std::this_thread::get_id());
  EXPECT_FALSE(executor.OnExecutorThread());
}

TEST(ExecutorTest, TimersRunAtTheirTimeInTimeOrder) {
  Executor executor;
  const auto start = Clock::now();
  std::mutex mutex;
  std::vector<std::pair<int, Clock::duration>> ran;
  std::promise<void> done;
  auto record = [&](int id) {
    return [&, id] {
      std::lock_guard lock(mutex);
      ran.emplace_back(id, Clock::now() - start);
      if (ran.size() == 3) done.set_value();
    };
  };
  // Scheduled out of order; two at the same time run in the order they were scheduled.
  executor.Schedule(start + 120ms, record(3));
  executor.Schedule(start + 40ms, record(1));
  executor.Schedule(start + 120ms, record(4));
  const Executor::TimerId cancelled = executor.Schedule(start + 80ms, record(99));
  EXPECT_TRUE(executor.Cancel(cancelled));
  EXPECT_FALSE(executor.Cancel(cancelled));  // once only
  ASSERT_EQ(done.get_future().wait_for(5s), std::future_status::ready);
  std::this_thread::sleep_for(20ms);  // a fourth would show up here
  std::lock_guard lock(mutex);
  ASSERT_EQ(ran.size(), 3u);
  EXPECT_EQ(ran[0].first, 1);
  EXPECT_EQ(ran[1].first, 3);
  EXPECT_EQ(ran[2].first, 4);
  EXPECT_GE(ran[0].second, 40ms);
  EXPECT_GE(ran[1].second, 120ms);
  EXPECT_EQ(executor.pending_timers(), 0u);
}

// The thread sleeps towards its earliest timer; one scheduled sooner must wake it. (Without the
// wake-up in Schedule, the short timer runs only after the long one's 60 s.)
TEST(ExecutorTest, ATimerDueSoonerWakesTheSleepingThread) {
  Executor executor;
  std::atomic<bool> long_ran{false};
  executor.Schedule(Clock::now() + 60s, [&] { long_ran = true; });
  std::this_thread::sleep_for(50ms);  // the thread is asleep towards the 60 s timer now
  std::promise<Clock::time_point> fired;
  const auto start = Clock::now();
  executor.Schedule(start + 100ms, [&] { fired.set_value(Clock::now()); });
  auto f = fired.get_future();
  ASSERT_EQ(f.wait_for(10s), std::future_status::ready) << "the 100 ms timer waited behind the 60 s one";
  EXPECT_GE(f.get() - start, 100ms);
  EXPECT_FALSE(long_ran.load());
  EXPECT_EQ(executor.pending_timers(), 1u);
}

TEST(ExecutorTest, JobsMayPostScheduleAndCancel) {
  Executor executor;
  std::promise<bool> result;
  executor.Post([&] {
    EXPECT_TRUE(executor.OnExecutorThread());
    const auto id = executor.Schedule(Clock::now() + 1h, [] {});
    const bool cancelled = executor.Cancel(id);
    executor.Post([&, cancelled] { result.set_value(cancelled); });
  });
  auto f = result.get_future();
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_TRUE(f.get());
}

TEST(ExecutorTest, AThrowingJobIsContainedAndTheNextOneRuns) {
  Executor executor;
  std::promise<void> next;
  executor.Post([] { throw std::runtime_error("boom"); });
  executor.Post([&] { next.set_value(); });
  EXPECT_EQ(next.get_future().wait_for(5s), std::future_status::ready);
}

// Stop runs what is queued, including what those jobs post, drops timers, and refuses more.
TEST(ExecutorTest, StopDrainsJobsDropsTimersAndJoins) {
  std::atomic<int> jobs{0};
  std::atomic<bool> timer_ran{false};
  Executor executor;
  std::promise<void> gate;
  std::shared_future<void> open = gate.get_future().share();
  executor.Post([open] { open.wait(); });  // holds the thread while more is queued
  for (int i = 0; i < 10; ++i) {
    executor.Post([&] {
      if (++jobs == 10) executor.Post([&] { ++jobs; });  // posted while stopping: still runs
    });
  }
  executor.Schedule(Clock::now() + 1h, [&] { timer_ran = true; });
  std::thread opener([&] {
    std::this_thread::sleep_for(50ms);
    gate.set_value();
  });
  executor.Stop();
  opener.join();
  EXPECT_EQ(jobs.load(), 11);
  EXPECT_FALSE(timer_ran.load());  // Stop did not wait an hour for it: dropped
  EXPECT_EQ(executor.pending_timers(), 0u);
  EXPECT_FALSE(executor.Post([] {}));
  EXPECT_EQ(executor.Schedule(Clock::now(), [] {}).serial, 0u);
  executor.Stop();  // idempotent
}

}  // namespace
}  // namespace framegraph::client::internal
