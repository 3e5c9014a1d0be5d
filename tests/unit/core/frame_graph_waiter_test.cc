// FrameGraph transformable requests (tf2 §1.7 plus ros/geometry2#524 and the #992 deadlock class).
#include <atomic>
#include <limits>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::core {
namespace {

TimePoint S(double seconds) { return FromSeconds(seconds); }
QueryTime At(double seconds) { return QueryTime::At(FromSeconds(seconds)); }
RigidTransform X(double x) { return RigidTransform::Make(Rotation(), {x, 0, 0}).value(); }
constexpr std::uint64_t kImpossibleHandle = std::numeric_limits<std::uint64_t>::max();

struct Recorder {
  std::vector<Transformability> outcomes;
  std::vector<std::thread::id> threads;
  FrameGraph::TransformableCallback Callback() {
    return [this](Transformability t) {
      outcomes.push_back(t);
      threads.push_back(std::this_thread::get_id());
    };
  }
};

TEST(FrameGraphWaiterTest, AvailableNowRunsBeforeReturningAndReturnsZero) {
  FrameGraph g;
  ASSERT_TRUE(g.Set("a", "b", S(1), X(1), false).ok());
  Recorder rec;
  EXPECT_EQ(g.AddTransformableRequest("a", "b", At(1), rec.Callback()), 0U);
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kAvailable);
  EXPECT_EQ(g.AddTransformableRequest("zz", "zz", At(1), rec.Callback()), 0U);  // same frame
  EXPECT_EQ(rec.outcomes.size(), 2U);
}

TEST(FrameGraphWaiterTest, BecomesAvailableOnTheInsertingThread) {
  FrameGraph g;
  ASSERT_TRUE(g.Set("a", "b", S(1), X(1), false).ok());
  ASSERT_TRUE(g.Set("a", "b", S(2), X(2), false).ok());
  Recorder rec;
  const std::uint64_t h = g.AddTransformableRequest("a", "b", At(3), rec.Callback());
  EXPECT_NE(h, 0U);
  EXPECT_NE(h, kImpossibleHandle);
  EXPECT_TRUE(rec.outcomes.empty());
  ASSERT_TRUE(g.Set("a", "b", S(2.5), X(2.5), false).ok());  // still not enough
  EXPECT_TRUE(rec.outcomes.empty());
  std::thread writer([&] { ASSERT_TRUE(g.Set("a", "b", S(3.5), X(3.5), false).ok()); });
  const std::thread::id writer_id = writer.get_id();
  writer.join();
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kAvailable);
  EXPECT_EQ(rec.threads[0], writer_id);
  EXPECT_FALSE(g.CancelTransformableRequest(h));  // already completed
}

TEST(FrameGraphWaiterTest, UnknownFramesAreResolvedLater) {
  FrameGraph g;
  Recorder rec;
  const std::uint64_t h = g.AddTransformableRequest("map", "base", At(5), rec.Callback());
  EXPECT_NE(h, 0U);
  ASSERT_TRUE(g.Set("map", "odom", S(5), X(1), false).ok());
  EXPECT_TRUE(rec.outcomes.empty());
  ASSERT_TRUE(g.Set("odom", "base", S(5), X(2), false).ok());
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kAvailable);
}

TEST(FrameGraphWaiterTest, ReindexesWhenTheChainGrows) {
  // The request first depends on {map} and {base}; once base -> odom exists, it depends on odom
  // too, so an insert of odom's link (which the child-only index must catch) completes it.
  FrameGraph g;
  Recorder rec;
  g.AddTransformableRequest("map", "base", At(5), rec.Callback());
  ASSERT_TRUE(g.Set("odom", "base", S(5), X(2), false).ok());
  EXPECT_TRUE(rec.outcomes.empty());
  ASSERT_TRUE(g.Set("map", "odom", S(5), X(1), false).ok());
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kAvailable);
}

TEST(FrameGraphWaiterTest, UnrelatedInsertsDoNotComplete) {
  FrameGraph g;
  ASSERT_TRUE(g.Set("a", "b", S(1), X(1), false).ok());
  ASSERT_TRUE(g.Set("a", "b", S(2), X(1), false).ok());
  Recorder rec;
  g.AddTransformableRequest("a", "b", At(3), rec.Callback());
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(g.Set("x", "y", S(10 + i), X(1), false).ok());
  EXPECT_TRUE(rec.outcomes.empty());
}

TEST(FrameGraphWaiterTest, CancelRunsTheCallbackOnce) {
  FrameGraph g;
  Recorder rec;
  const std::uint64_t h = g.AddTransformableRequest("a", "b", At(3), rec.Callback());
  EXPECT_TRUE(g.CancelTransformableRequest(h));
  EXPECT_FALSE(g.CancelTransformableRequest(h));
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kCancelled);
  ASSERT_TRUE(g.Set("a", "b", S(3), X(1), false).ok());
  EXPECT_EQ(rec.outcomes.size(), 1U);
}

TEST(FrameGraphWaiterTest, TooOldForTheCacheIsImpossible) {
  // tf2: time + cache_time < latest common time.
  FrameGraph g;  // 10 s
  for (int s = 20; s <= 30; ++s) ASSERT_TRUE(g.Set("a", "b", S(s), X(s), false).ok());
  Recorder rec;
  EXPECT_EQ(g.AddTransformableRequest("a", "b", At(5), rec.Callback()), kImpossibleHandle);
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kImpossible);
}

TEST(FrameGraphWaiterTest, InvalidNamesAreImpossibleAtOnce) {
  FrameGraph g;
  Recorder rec;
  EXPECT_EQ(g.AddTransformableRequest("/a", "b", At(1), rec.Callback()), kImpossibleHandle);
  EXPECT_EQ(g.AddTransformableRequest("a", "", At(1), rec.Callback()), kImpossibleHandle);
  ASSERT_EQ(rec.outcomes.size(), 2U);
  EXPECT_EQ(rec.outcomes[1], Transformability::kImpossible);
}

TEST(FrameGraphWaiterTest, BecomesImpossibleAsDataMovesOn) {
  FrameGraph g;
  ASSERT_TRUE(g.Set("a", "b", S(10), X(1), false).ok());
  ASSERT_TRUE(g.Set("a", "b", S(11), X(1), false).ok());
  Recorder rec;
  // 9.5: past extrapolation but still fillable (9.5 >= 11 - 10): pending.
  const std::uint64_t h = g.AddTransformableRequest("a", "b", At(9.5), rec.Callback());
  EXPECT_NE(h, kImpossibleHandle);
  EXPECT_TRUE(rec.outcomes.empty());
  ASSERT_TRUE(g.Set("a", "b", S(30), X(1), false).ok());
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kImpossible);
}

TEST(FrameGraphWaiterTest, PastExtrapolationThatCanNeverBeFilledFailsAtOnce) {
  // ros/geometry2#524. a -> b has 12..13 s, b -> c has 1..2 s: the latest common time is 2, so
  // tf2's rule (1.5 + 10 < 2) does not fire, but a -> b can never get data at 1.5 (< 13 - 10).
  FrameGraph g;
  ASSERT_TRUE(g.Set("a", "b", S(12), X(1), false).ok());
  ASSERT_TRUE(g.Set("a", "b", S(13), X(1), false).ok());
  ASSERT_TRUE(g.Set("b", "c", S(1), X(1), false).ok());
  ASSERT_TRUE(g.Set("b", "c", S(2), X(1), false).ok());
  Recorder rec;
  EXPECT_EQ(g.AddTransformableRequest("a", "c", At(1.5), rec.Callback()), kImpossibleHandle);
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kImpossible);
  // A past extrapolation that late data could still fill stays pending.
  Recorder rec2;
  EXPECT_NE(g.AddTransformableRequest("a", "b", At(11.5), rec2.Callback()), kImpossibleHandle);
  EXPECT_TRUE(rec2.outcomes.empty());
  ASSERT_TRUE(g.Set("a", "b", S(11), X(1), false).ok());
  ASSERT_EQ(rec2.outcomes.size(), 1U);
  EXPECT_EQ(rec2.outcomes[0], Transformability::kAvailable);
}

TEST(FrameGraphWaiterTest, CallbacksMayCallBackIntoTheGraph) {
  // No lock is held while a callback runs (the #992 deadlock class).
  FrameGraph g;
  ASSERT_TRUE(g.Set("a", "b", S(1), X(1), false).ok());
  bool ran = false;
  g.AddTransformableRequest("a", "b", At(2), [&](Transformability t) {
    EXPECT_EQ(t, Transformability::kAvailable);
    EXPECT_TRUE(g.Lookup("a", "b", S(2)).ok());
    EXPECT_TRUE(g.Set("a", "c", S(2), X(5), false).ok());
    const std::uint64_t h = g.AddTransformableRequest("a", "c", At(9), [](Transformability) {});
    EXPECT_TRUE(g.CancelTransformableRequest(h));
    ran = true;
  });
  ASSERT_TRUE(g.Set("a", "b", S(2), X(2), false).ok());
  EXPECT_TRUE(ran);
}

TEST(FrameGraphWaiterTest, LatestRequestWaitsForConnection) {
  FrameGraph g;
  ASSERT_TRUE(g.Set("a", "b", S(1), X(1), false).ok());
  Recorder rec;
  g.AddTransformableRequest("a", "c", QueryTime::Latest(), rec.Callback());
  EXPECT_TRUE(rec.outcomes.empty());
  ASSERT_TRUE(g.Set("b", "c", S(1), X(1), false).ok());
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kAvailable);
}

TEST(FrameGraphWaiterTest, DestructionCancelsPendingRequests) {
  Recorder rec;
  {
    FrameGraph g;
    g.AddTransformableRequest("a", "b", At(3), rec.Callback());
  }
  ASSERT_EQ(rec.outcomes.size(), 1U);
  EXPECT_EQ(rec.outcomes[0], Transformability::kCancelled);
}

TEST(FrameGraphWaiterTest, ManyWaitersOneWriter) {
  FrameGraph g;
  std::atomic<int> available{0};
  for (int i = 0; i < 100; ++i) {
    g.AddTransformableRequest("w", StrCat("r", std::to_string(i % 10)), At(1 + i % 5), [&](Transformability t) {
      if (t == Transformability::kAvailable) ++available;
    });
  }
  for (int s = 1; s <= 5; ++s) {
    for (int r = 0; r < 10; ++r) ASSERT_TRUE(g.Set("w", StrCat("r", std::to_string(r)), S(s), X(1), false).ok());
  }
  EXPECT_EQ(available.load(), 100);
}

}  // namespace
}  // namespace framegraph::core
