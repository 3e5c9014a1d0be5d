#include "framegraph/core/time.h"

#include <cmath>
#include <cstdint>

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

TEST(QueryTimeTest, LatestIsItsOwnValueNotATimePoint) {
  EXPECT_TRUE(QueryTime::Latest().is_latest());
  EXPECT_FALSE(QueryTime::At(kTimeZero).is_latest());  // 1970 is a time like any other
  EXPECT_EQ(QueryTime::At(kTimeZero).time(), kTimeZero);
  EXPECT_NE(QueryTime::At(kTimeZero), QueryTime::Latest());
  // The edges' convention, read in one place.
  EXPECT_EQ(QueryTime::FromEdge(kTimeZero), QueryTime::Latest());
  EXPECT_EQ(QueryTime::FromEdge(FromSeconds(2)), QueryTime::At(FromSeconds(2)));
  EXPECT_EQ(QueryTime::Latest().ToEdge(), kTimeZero);
  EXPECT_EQ(QueryTime::At(FromSeconds(2)).ToEdge(), FromSeconds(2));
}

TEST(TimeTest, TimeFromSecondsRefusesWhatCannotBeATime) {
  ASSERT_TRUE(TimeFromSeconds(1.5, "time").ok());
  EXPECT_EQ(*TimeFromSeconds(1.5, "time"), FromSeconds(1.5));
  EXPECT_TRUE(TimeFromSeconds(-9.2e9, "time").ok());
  EXPECT_EQ(TimeFromSeconds(std::nan(""), "time").error().message, "field \"time\" must be finite, got nan");
  EXPECT_EQ(TimeFromSeconds(-HUGE_VAL, "stamp").error().message, "field \"stamp\" must be finite, got -inf");
  EXPECT_EQ(TimeFromSeconds(1e300, "time").error().message,
            "field \"time\" is out of range: 1e+300 s (times are seconds since 1970, at most 9.2e9 in magnitude)");
  EXPECT_EQ(TimeFromSeconds(9.2e9 + 1e3, "t").error().code, ErrorCode::kInvalidArgument);
}

TEST(TimeTest, WireTimesAreInt32Seconds) {
  const auto ns = [](std::int64_t n) { return FromNanoseconds(n); };
  constexpr std::int64_t kS = 1'000'000'000;
  EXPECT_TRUE(ValidateWireTime(kTimeZero, "stamp").ok());
  EXPECT_TRUE(ValidateWireTime(ns(((std::int64_t{1} << 31) - 1) * kS + 999'999'999), "stamp").ok());  // last ns
  EXPECT_FALSE(ValidateWireTime(ns((std::int64_t{1} << 31) * kS), "stamp").ok());                     // 2^31 s
  EXPECT_TRUE(ValidateWireTime(ns(-(std::int64_t{1} << 31) * kS), "stamp").ok());                     // -2^31 s
  EXPECT_FALSE(ValidateWireTime(ns(-(std::int64_t{1} << 31) * kS - 1), "stamp").ok());  // floors to -2^31 - 1
  EXPECT_TRUE(ValidateWireTime(FromSeconds(-0.5), "stamp").ok());                       // {sec -1, nanosec 5e8}
  const Status s = ValidateWireTime(FromSeconds(4294967297.25), "stamp");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.error().message,
            "field \"stamp\" is outside the range the DDS wire carries: 4294967297.250000 s is not in "
            "[-2147483648, 2147483648) s (int32 seconds, as ROS 2 stamps)");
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
