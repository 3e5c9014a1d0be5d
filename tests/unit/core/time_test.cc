#include "framegraph/core/time.h"

#include <gtest/gtest.h>

#include "framegraph/core/result.h"

namespace framegraph::core {
namespace {

TEST(TimeTest, SecondsRoundTripToTheNanosecond) {
  EXPECT_EQ(ToNanoseconds(FromSeconds(1.5)), 1'500'000'000);
  EXPECT_EQ(ToNanoseconds(FromSeconds(-1.7)), -1'700'000'000);
  EXPECT_DOUBLE_EQ(ToSeconds(FromNanoseconds(2'250'000'000)), 2.25);
}

TEST(TimeTest, FormatsLikeTf2DisplayTimePoint) {
  EXPECT_EQ(FormatSeconds(FromSeconds(1.5)), "1.500000");
  EXPECT_EQ(FormatSeconds(kTimeZero), "0.000000");
  EXPECT_EQ(FormatSeconds(FromNanoseconds(1'234'567'890'123'456'789)), "1234567890.123457");
  EXPECT_EQ(FormatSeconds(FromNanoseconds(999'999'999)), "1.000000");
  EXPECT_EQ(FormatSeconds(FromSeconds(-0.5)), "-0.500000");
}

TEST(ResultTest, CodesSpellAsTheBatchContract) {
  EXPECT_EQ(ToString(ErrorCode::kLookup), "LOOKUP");
  EXPECT_EQ(ToString(ErrorCode::kConnectivity), "CONNECTIVITY");
  EXPECT_EQ(ToString(ErrorCode::kExtrapolation), "EXTRAPOLATION");
  EXPECT_EQ(ToString(ErrorCode::kInvalidArgument), "INVALID_ARGUMENT");
  EXPECT_EQ(ToString(ErrorCode::kParse), "PARSE");
  EXPECT_EQ(ToString(ExtrapolationKind::kNoData), "no_data");
}

TEST(ResultTest, HoldsValueOrError) {
  Result<int> good = 3;
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 3);
  Result<int> bad = InvalidArgument("nope");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad.error().message, "nope");
}

}  // namespace
}  // namespace framegraph::core
