// FRAMEGRAPH_ASSERT / FRAMEGRAPH_DEMAND: the macros themselves, and the checks placed in the core
// that a caller can reach. Debug-only checks are guarded by kFramegraphAssertIsArmed, as Drake's
// tests guard theirs with kDrakeAssertIsArmed.
#include "framegraph/core/assert.h"

#include <gtest/gtest.h>

#include "framegraph/core/rotation.h"

namespace framegraph::core {
namespace {

int Touch(int* counter) { return ++*counter; }

TEST(AssertDeathTest, DemandAlwaysAborts) {
  EXPECT_DEATH(FRAMEGRAPH_DEMAND(1 + 1 == 3), "framegraph: FRAMEGRAPH_DEMAND failed: 1 \\+ 1 == 3 at .*assert_test.cc:");
  FRAMEGRAPH_DEMAND(1 + 1 == 2);  // a true condition passes
}

TEST(AssertDeathTest, AssertAbortsWhenArmed) {
  if (!kFramegraphAssertIsArmed) GTEST_SKIP() << "FRAMEGRAPH_ASSERT is not armed in this build (NDEBUG)";
  EXPECT_DEATH(FRAMEGRAPH_ASSERT(2 < 1), "framegraph: FRAMEGRAPH_ASSERT failed: 2 < 1 at ");
  FRAMEGRAPH_ASSERT(1 < 2);
}

TEST(AssertTest, DisarmedAssertDoesNotEvaluateItsCondition) {
  int counter = 0;
  FRAMEGRAPH_ASSERT(Touch(&counter) > 0);
  EXPECT_EQ(counter, kFramegraphAssertIsArmed ? 1 : 0);
  FRAMEGRAPH_DEMAND(Touch(&counter) > 0);
  EXPECT_EQ(counter, kFramegraphAssertIsArmed ? 2 : 1);
}

TEST(AssertDeathTest, MakeUncheckedChecksItsUnitPreconditionWhenArmed) {
  // Valid: unit, either sign (canonicalised to w >= 0).
  EXPECT_EQ(Rotation::MakeUnchecked(Eigen::Quaterniond(-1, 0, 0, 0)).quaternion().w(), 1.0);
  if (!kFramegraphAssertIsArmed) GTEST_SKIP() << "FRAMEGRAPH_ASSERT is not armed in this build (NDEBUG)";
  EXPECT_DEATH(Rotation::MakeUnchecked(Eigen::Quaterniond(2, 0, 0, 0)), "FRAMEGRAPH_ASSERT failed: .*squaredNorm");
  EXPECT_DEATH(Rotation::MakeUnchecked(Eigen::Quaterniond(1, 1e-4, 0, 0)), "FRAMEGRAPH_ASSERT failed");
}

}  // namespace
}  // namespace framegraph::core
