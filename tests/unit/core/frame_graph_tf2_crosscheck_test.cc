// Cross-check against the real tf2::BufferCore (ROS 1 tf2 0.7.6 from libtf2-dev, through the
// benchmark's C++17 wrapper) on random scenarios: the same inserts into both, then random lookups
// (interpolated, exact, latest, outside the data); both must agree on success or failure and on
// the transform. Only behaviours where ROS 1 and ROS 2 agree are exercised (unique stamps per
// link, everything inside cache_time, no static frames). Without libtf2-dev (cmake prints so) the
// test is built as a GTEST_SKIP that says why, so a missing reference never reads as a pass.
#include <gtest/gtest.h>

#ifndef FRAMEGRAPH_TEST_WITH_TF2

namespace framegraph::core {
namespace {
TEST(FrameGraphTf2CrossCheckTest, RandomScenariosAgreeWithTf2) {
  GTEST_SKIP() << "built without ROS 1 tf2: install Debian's libtf2-dev (scripts/setup.sh does) and re-run cmake "
                  "to cross-check FrameGraph against tf2::BufferCore";
}
}  // namespace
}  // namespace framegraph::core

#else

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/str_cat.h"
#include "tf2_baseline.h"

namespace framegraph::core {
namespace {

TEST(FrameGraphTf2CrossCheckTest, RandomScenariosAgreeWithTf2) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int compared_ok = 0;
  int compared_fail = 0;
  for (int scenario = 0; scenario < 40; ++scenario) {
    FrameGraph g;
    framegraph::bench::Tf2Baseline tf2(10.0);
    // A random tree of 7 frames (frame i's parent is a random earlier frame) ...
    constexpr int kFrames = 7;
    std::vector<std::string> names;
    // StrCat, not "f" + std::to_string(i): g++ 12 at -O3 misreports that under -Wrestrict
    // (GCC bug 105329), which broke the Release build.
    for (int i = 0; i < kFrames; ++i) names.push_back(StrCat("f", std::to_string(i)));
    std::vector<int> parent(kFrames, -1);
    for (int i = 1; i < kFrames; ++i) parent[static_cast<std::size_t>(i)] = static_cast<int>(rng() % static_cast<unsigned>(i));
    // ... and a second tree, to get connectivity failures.
    names.push_back("g0");
    names.push_back("g1");
    // Samples: 1..6 per link at random increasing times in [1, 8] s.
    const auto insert = [&](const std::string& p, const std::string& c, double t) {
      const auto R = Rotation::FromQuaternion(u(rng), u(rng), u(rng), u(rng)).value();
      const Eigen::Vector3d xyz(3 * u(rng), 3 * u(rng), 3 * u(rng));
      const Eigen::Quaterniond& q = R.quaternion();
      const double pv[3] = {xyz.x(), xyz.y(), xyz.z()};
      const double qv[4] = {q.w(), q.x(), q.y(), q.z()};
      ASSERT_TRUE(g.Set(p, c, FromSeconds(t), RigidTransform(R, xyz), false).ok());
      ASSERT_TRUE(tf2.Insert(p, c, t, pv, qv));
    };
    for (int i = 1; i < kFrames; ++i) {
      const int n = 1 + static_cast<int>(rng() % 6);
      double t = 1.0 + std::floor((u(rng) + 1) * 100) / 100;
      for (int k = 0; k < n; ++k) {
        insert(names[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])], names[static_cast<std::size_t>(i)], t);
        t += 0.25 + std::floor((u(rng) + 1) * 50) / 100;
      }
    }
    insert("g0", "g1", 2.0);
    insert("g0", "g1", 3.0);
    for (int query = 0; query < 200; ++query) {
      const std::string& a = names[rng() % names.size()];
      const std::string& b = names[rng() % names.size()];
      if (a == b) continue;
      const double t = rng() % 8 == 0 ? 0.0 : 0.5 + std::floor((u(rng) + 1) * 500) / 100;
      const auto mine = t == 0 ? g.LookupLatest(a, b) : g.Lookup(a, b, FromSeconds(t));
      double stamp = 0;
      double p[3];
      double q[4];
      std::string err;
      const bool theirs = tf2.TryLookup(a, b, t, &stamp, p, q, &err);
      ASSERT_EQ(mine.ok(), theirs) << a << " <- " << b << " at " << t << ": framegraph "
                                   << (mine.ok() ? std::string("ok") : mine.error().message) << " / tf2 " << err;
      if (!theirs) {
        ++compared_fail;
        continue;
      }
      ++compared_ok;
      EXPECT_NEAR(ToSeconds(mine->stamp), stamp, 1e-9);
      const Eigen::Vector3d& pm = mine->X_target_source.translation();
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(pm[i], p[i], 1e-9) << a << " <- " << b << " at " << t;
      const Eigen::Quaterniond& qm = mine->X_target_source.rotation().quaternion();
      const double dot = qm.w() * q[0] + qm.x() * q[1] + qm.y() * q[2] + qm.z() * q[3];
      EXPECT_NEAR(std::abs(dot), 1.0, 1e-9) << a << " <- " << b << " at " << t;
    }
  }
  EXPECT_GT(compared_ok, 500);
  EXPECT_GT(compared_fail, 500);
  RecordProperty("compared_ok", compared_ok);
  RecordProperty("compared_fail", compared_fail);
}

}  // namespace
}  // namespace framegraph::core

#endif  // FRAMEGRAPH_TEST_WITH_TF2
