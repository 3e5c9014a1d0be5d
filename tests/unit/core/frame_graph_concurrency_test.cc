// Bounded stress test: 4 readers + 1 writer. The writer inserts an analytic trajectory for which
// lerp + slerp are exact (constant velocity, rotation about a fixed axis per link); every reader
// result must equal the analytic value at the returned stamp to 1e-9 (no torn reads), and every
// failure must be an extrapolation (data pruned or not yet written). The writer also churns
// frames (create / remove), static/dynamic switches and name-table growth, so that buffers,
// frames and tables are retired while readers run.
#include <atomic>
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::core {
namespace {

// Frames: W world, A, B (dynamic), C (static in B).
Eigen::Quaterniond AxisQuat(const Eigen::Vector3d& axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

struct Analytic {
  static Eigen::Quaterniond q_WA(double t) { return AxisQuat({0.2, 0.3, 1.0}, 0.7 * t + 0.1); }
  static Eigen::Vector3d p_WA(double t) { return {1.0 + 0.5 * t, -0.25 * t, 2.0}; }
  static Eigen::Quaterniond q_AB(double t) { return AxisQuat({1.0, -0.4, 0.1}, -0.3 * t + 0.5); }
  static Eigen::Vector3d p_AB(double t) { return {0.1 * t, 1.0, -0.05 * t}; }
  static Eigen::Quaterniond q_BC() { return AxisQuat({0, 1, 0}, 0.4); }
  static Eigen::Vector3d p_BC() { return {0, 0, 0.3}; }

  /// X_WC(t) as a 4×4 matrix.
  static Eigen::Matrix4d X_WC(double t) {
    Eigen::Matrix4d X_WA = Eigen::Matrix4d::Identity();
    X_WA.topLeftCorner<3, 3>() = q_WA(t).toRotationMatrix();
    X_WA.topRightCorner<3, 1>() = p_WA(t);
    Eigen::Matrix4d X_AB = Eigen::Matrix4d::Identity();
    X_AB.topLeftCorner<3, 3>() = q_AB(t).toRotationMatrix();
    X_AB.topRightCorner<3, 1>() = p_AB(t);
    Eigen::Matrix4d X_BC = Eigen::Matrix4d::Identity();
    X_BC.topLeftCorner<3, 3>() = q_BC().toRotationMatrix();
    X_BC.topRightCorner<3, 1>() = p_BC();
    return X_WA * X_AB * X_BC;
  }
};

RigidTransform Make(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  return RigidTransform::Make(Rotation::FromQuaternion(q.w(), q.x(), q.y(), q.z()).value(), p).value();
}

Eigen::Matrix4d ToMatrix(const RigidTransform& X) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = X.rotation().ToMatrix();
  M.topRightCorner<3, 1>() = X.translation();
  return M;
}

TEST(FrameGraphConcurrencyTest, ReadersNeverSeeTornOrInconsistentData) {
  // Samples of the churn frames below "arrive" an hour early, so that expiry (which measures
  // silence in arrival time) removes them while the chain, fed all along, stays.
  std::atomic<bool> arrive_early{false};
  FrameGraphOptions options;
  options.cache_time = std::chrono::milliseconds(500);
  options.arrival_clock = [&arrive_early] {
    return std::chrono::steady_clock::now() - (arrive_early.load() ? std::chrono::hours(1) : std::chrono::hours(0));
  };
  FrameGraph g(options);
  constexpr double kDt = 0.001;  // 1 ms between stamps (simulated time)
  ASSERT_TRUE(g.Set("b", "c", kTimeZero, Make(Analytic::q_BC(), Analytic::p_BC()), true).ok());
  std::atomic<int> written{0};  // stamps fully written (both links)
  const auto write_stamp = [&](int k) {
    const double t = k * kDt;
    ASSERT_TRUE(g.Set("w", "a", FromSeconds(t), Make(Analytic::q_WA(t), Analytic::p_WA(t)), false).ok());
    ASSERT_TRUE(g.Set("a", "b", FromSeconds(t), Make(Analytic::q_AB(t), Analytic::p_AB(t)), false).ok());
  };
  for (int k = 1; k <= 10; ++k) write_stamp(k);
  written = 10;

  std::atomic<bool> stop{false};
  std::atomic<long> ok_count{0};
  std::atomic<long> failures{0};
  std::atomic<long> bad{0};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);

  std::thread writer([&] {
    int k = 11;
    while (std::chrono::steady_clock::now() < deadline && k < 200000) {
      write_stamp(k);
      written.store(k, std::memory_order_release);
      if (k % 97 == 0) {  // churn: a frame that goes stale and is removed, plus a static/dynamic flip
        const std::string tmp = "tmp" + std::to_string(k);
        arrive_early = true;
        EXPECT_TRUE(g.Set("w", tmp, FromSeconds(k * kDt - 100), RigidTransform(), false).ok());
        arrive_early = false;
        EXPECT_TRUE(g.Set("w", "flip", FromSeconds(k * kDt), RigidTransform(), (k / 97) % 2 == 0).ok());
        EXPECT_GE(g.RemoveStaleFrames(std::chrono::steady_clock::now(), std::chrono::minutes(10)), 1U);
      }
      ++k;
    }
    stop = true;
  });

  std::vector<std::thread> readers;
  for (int r = 0; r < 4; ++r) {
    readers.emplace_back([&, r] {
      std::mt19937_64 rng(static_cast<unsigned>(r) + 1);
      std::uniform_real_distribution<double> back(-0.002, 0.6);
      while (!stop.load(std::memory_order_relaxed)) {
        const int k = written.load(std::memory_order_acquire);
        const bool latest = rng() % 4 == 0;
        const QueryTime t = latest ? QueryTime::Latest() : QueryTime::At(FromSeconds(k * kDt - back(rng)));
        // The time-travel form through "w" at one time is the identity.
        const bool travel = !latest && rng() % 2 == 0;
        const auto res = travel ? g.Lookup("c", t, "c", t, "w") : g.Lookup("w", "c", t);
        if (res.ok()) {
          const double ts = ToSeconds(res->stamp);
          const Eigen::Matrix4d expected = travel ? Eigen::Matrix4d::Identity() : Analytic::X_WC(ts);
          const Eigen::Matrix4d got = ToMatrix(res->X_target_source);
          if ((got - expected).cwiseAbs().maxCoeff() > 1e-9) {
            ++bad;
            ADD_FAILURE() << "inconsistent at t=" << ts << " travel=" << travel << "\n" << got << "\n" << expected;
          }
          ++ok_count;
        } else {
          if (res.error().code != ErrorCode::kExtrapolation) {
            ++bad;
            ADD_FAILURE() << res.error().message;
          }
          ++failures;
        }
        if (const Status can = g.CanTransformLatest("w", "c"); !can.ok()) {
          ++bad;
          ADD_FAILURE() << can.error().message;
        }
        if (!g.FindFrame("a").has_value()) {
          ++bad;
          ADD_FAILURE() << "frame a not found";
        }
      }
    });
  }
  writer.join();
  for (auto& th : readers) th.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(ok_count.load(), 1000);
  RecordProperty("lookups_ok", static_cast<int>(ok_count.load()));
  RecordProperty("lookups_failed", static_cast<int>(failures.load()));
}

TEST(FrameGraphConcurrencyTest, ConcurrentWritersSerialise) {
  FrameGraph g;
  std::vector<std::thread> writers;
  for (int w = 0; w < 3; ++w) {
    writers.emplace_back([&, w] {
      for (int i = 0; i < 2000; ++i) {
        const std::string child = StrCat("c", std::to_string(w), "_", std::to_string(i % 50));
        EXPECT_TRUE(g.Set("root", child, FromSeconds(1 + i * 0.001), RigidTransform(), false).ok());
      }
    });
  }
  for (auto& th : writers) th.join();
  EXPECT_EQ(g.Frames().size(), 150U);
  EXPECT_TRUE(g.LookupLatest("c0_1", "c2_49").ok());
}

}  // namespace
}  // namespace framegraph::core
