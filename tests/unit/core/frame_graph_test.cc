// FrameGraph: every tf2 behaviour of docs/tf2_semantics.md (ROS 2 flavour).
// Expected values are hand-computed or taken from the reference's confirmed tables.
#include "framegraph/core/frame_graph.h"

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include "framegraph/core/str_cat.h"

namespace framegraph::core {
namespace {

constexpr double kTol = 1e-6;  // the reference tables are printed to 6 decimals

TimePoint S(double seconds) { return FromSeconds(seconds); }

RigidTransform Xyz(double x, double y, double z, double yaw_rad = 0, double roll_rad = 0, double pitch_rad = 0) {
  return RigidTransform::Make(Rotation::FromRollPitchYaw(roll_rad, pitch_rad, yaw_rad).value(), {x, y, z}).value();
}

void ExpectTranslation(const Result<StampedTransform>& r, double x, double y, double z) {
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->X_target_source.translation().x(), x, kTol);
  EXPECT_NEAR(r->X_target_source.translation().y(), y, kTol);
  EXPECT_NEAR(r->X_target_source.translation().z(), z, kTol);
}

void ExpectQuaternion(const Result<StampedTransform>& r, double w, double x, double y, double z) {
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Eigen::Quaterniond& q = r->X_target_source.rotation().quaternion();
  // Same rotation up to sign.
  const double s = (q.w() * w + q.x() * x + q.y() * y + q.z() * z) < 0 ? -1.0 : 1.0;
  EXPECT_NEAR(s * q.w(), w, kTol);
  EXPECT_NEAR(s * q.x(), x, kTol);
  EXPECT_NEAR(s * q.y(), y, kTol);
  EXPECT_NEAR(s * q.z(), z, kTol);
}

void ExpectError(const Result<StampedTransform>& r, ErrorCode code, const std::string& message,
                 ExtrapolationKind kind = ExtrapolationKind::kNone) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, code);
  EXPECT_EQ(r.error().message, message);
  EXPECT_EQ(r.error().extrapolation, kind);
}

void ExpectError(const Status& r, ErrorCode code, const std::string& message,
                 ExtrapolationKind kind = ExtrapolationKind::kNone) {
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, code);
  EXPECT_EQ(r.error().message, message);
  EXPECT_EQ(r.error().extrapolation, kind);
}

void MustSet(FrameGraph& g, std::string_view parent, std::string_view child, double t, const RigidTransform& X,
             bool is_static = false) {
  const Status s = g.Set(parent, child, S(t), X, is_static, "test");
  ASSERT_TRUE(s.ok()) << s.error().message;
}

// ------------------------------------------------------------------------------------------ 1.1

TEST(FrameGraphTest, LookupDirectionIsTargetFromSource) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  ExpectTranslation(g.Lookup("a", "b", S(1)), 1, 0, 0);
  ExpectTranslation(g.Lookup("b", "a", S(1)), -1, 0, 0);
}

TEST(FrameGraphTest, ComposesThroughCommonAncestorWithRotation) {
  // Frames: w world; a at (1,0,0) yawed 90°; b at (0,2,0) in w. Point of b in a: R_aw (p_b - p_a).
  FrameGraph g;
  MustSet(g, "w", "a", 1, Xyz(1, 0, 0, M_PI / 2));
  MustSet(g, "w", "b", 1, Xyz(0, 2, 0));
  // p_ab_w = (-1, 2, 0); rotated by -90° about z: (2, 1, 0).
  const auto r = g.Lookup("a", "b", S(1));
  ExpectTranslation(r, 2, 1, 0);
  ExpectQuaternion(r, std::cos(M_PI / 4), 0, 0, -std::sin(M_PI / 4));
  EXPECT_EQ(r->stamp, S(1));
}

// ------------------------------------------------------------------------------------------ 1.3

TEST(FrameGraphTest, InterpolationTableFromReference) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, RigidTransform());
  MustSet(g, "a", "b", 3, Xyz(2, 4, -6, M_PI / 2));
  const auto ab = g.Lookup("a", "b", S(2));
  ExpectTranslation(ab, 1, 2, -3);
  ExpectQuaternion(ab, 0.923880, 0, 0, 0.382683);
  EXPECT_EQ(ab->stamp, S(2));
  const auto ba = g.Lookup("b", "a", S(2));
  ExpectTranslation(ba, -2.121320, -0.707107, 3);
  ExpectQuaternion(ba, 0.923880, 0, 0, -0.382683);
  const auto latest = g.LookupLatest("a", "b");
  ExpectTranslation(latest, 2, 4, -6);
  EXPECT_EQ(latest->stamp, S(3));
}

TEST(FrameGraphTest, ExactStampsReturnTheSampleItself) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 2, Xyz(2, 0, 0));
  MustSet(g, "a", "b", 3, Xyz(7, 0, 0));
  ExpectTranslation(g.Lookup("a", "b", S(1)), 1, 0, 0);
  ExpectTranslation(g.Lookup("a", "b", S(2)), 2, 0, 0);
  ExpectTranslation(g.Lookup("a", "b", S(3)), 7, 0, 0);
  ExpectTranslation(g.Lookup("a", "b", S(2.5)), 4.5, 0, 0);
}

TEST(FrameGraphTest, SlerpAtLargeAnglesAndShortPath) {
  FrameGraph g;
  // 0 -> 170° yaw: halfway is 85°.
  MustSet(g, "a", "b", 1, Xyz(0, 0, 0, 0));
  MustSet(g, "a", "b", 2, Xyz(0, 0, 0, 170.0 * M_PI / 180));
  ExpectQuaternion(g.Lookup("a", "b", S(1.5)), std::cos(85.0 * M_PI / 360), 0, 0, std::sin(85.0 * M_PI / 360));
  // 170° -> -170° yaw: the short path crosses 180°, a quarter of the way is 175°.
  MustSet(g, "a", "c", 1, Xyz(0, 0, 0, 170.0 * M_PI / 180));
  MustSet(g, "a", "c", 2, Xyz(0, 0, 0, -170.0 * M_PI / 180));
  ExpectQuaternion(g.Lookup("a", "c", S(1.25)), std::cos(175.0 * M_PI / 360), 0, 0, std::sin(175.0 * M_PI / 360));
}

TEST(FrameGraphTest, ReparentingExampleFromReference) {
  FrameGraph g;
  MustSet(g, "w", "a", 0, Xyz(0, 0, 0), true);
  MustSet(g, "w", "b", 0, Xyz(10, 0, 0), true);
  MustSet(g, "a", "c", 1, Xyz(1, 0, 0));
  MustSet(g, "a", "c", 2, Xyz(2, 0, 0));
  MustSet(g, "b", "c", 3, Xyz(3, 0, 0));
  MustSet(g, "b", "c", 4, Xyz(4, 0, 0));
  ExpectTranslation(g.Lookup("w", "c", S(1.5)), 1.5, 0, 0);
  ExpectTranslation(g.Lookup("w", "c", S(2.5)), 2.0, 0, 0);  // older sample, no interpolation
  ExpectTranslation(g.Lookup("w", "c", S(3.5)), 13.5, 0, 0);
  const auto latest = g.LookupLatest("w", "c");
  ExpectTranslation(latest, 14, 0, 0);
  EXPECT_EQ(latest->stamp, S(4));
}

TEST(FrameGraphTest, LatestCommonTimeExampleFromReference) {
  FrameGraph g;
  for (int s = 1; s <= 10; ++s) MustSet(g, "a", "b", s, Xyz(s, 0, 0));
  for (int s = 1; s <= 5; ++s) MustSet(g, "b", "c", s, Xyz(0, s, 0));
  for (int s = 3; s <= 8; ++s) MustSet(g, "a", "d", s, Xyz(0, 0, s));
  const auto ac = g.LookupLatest("a", "c");
  EXPECT_EQ(ac->stamp, S(5));
  ExpectTranslation(ac, 5, 5, 0);
  const auto cd = g.LookupLatest("c", "d");
  EXPECT_EQ(cd->stamp, S(5));
  ExpectTranslation(cd, -5, -5, 5);
  // Target as the direct parent, and source as an ancestor of the target.
  EXPECT_EQ(g.LookupLatest("b", "c")->stamp, S(5));
  EXPECT_EQ(g.LookupLatest("c", "a")->stamp, S(5));
  EXPECT_EQ(g.LookupLatest("d", "b")->stamp, S(8));
}

TEST(FrameGraphTest, TimeZeroIsATimeNotTheLatest) {
  // Inside the core no TimePoint means "latest" (time.h): Lookup at 0 asks for 1970-01-01.
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 2, Xyz(2, 0, 0));
  ExpectError(g.Lookup("a", "b", kTimeZero), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the past.  Requested time 0.000000 but the earliest data is at "
              "time 1.000000, when looking up transform from frame [b] to frame [a]",
              ExtrapolationKind::kPast);
  EXPECT_FALSE(g.CanTransform("a", "b", kTimeZero).ok());
  ExpectTranslation(g.LookupLatest("a", "b"), 2, 0, 0);
  EXPECT_TRUE(g.CanTransformLatest("a", "b").ok());
  ExpectTranslation(g.Lookup("a", "b", QueryTime::FromEdge(kTimeZero)), 2, 0, 0);  // the edges' 0
  // Data stamped 0 is found at 0 like any other stamp.
  MustSet(g, "a", "c", 0, Xyz(0, 7, 0));
  MustSet(g, "a", "c", 3, Xyz(0, 9, 0));
  ExpectTranslation(g.Lookup("a", "c", kTimeZero), 0, 7, 0);
  ExpectTranslation(g.LookupLatest("a", "c"), 0, 9, 0);
}

TEST(FrameGraphTest, LatestCommonTimeCountsADynamicStampOfZero) {
  // a->b dynamic only at 0, b->c at 5: there is no time both have data for. Before the core lost
  // its "0 = latest" sentinel, the walk at the resolved time 0 read c's newest sample (5) and
  // answered "ok at 0" with data from 5.
  FrameGraph g;
  MustSet(g, "a", "b", 0, Xyz(1, 0, 0));
  MustSet(g, "b", "c", 5, Xyz(0, 1, 0));
  ExpectError(g.LookupLatest("a", "c"), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation at time 0.000000, but only time 5.000000 is in the buffer, when "
              "looking up transform from frame [c] to frame [a]",
              ExtrapolationKind::kNoData);
  EXPECT_FALSE(g.CanTransformLatest("a", "c").ok());
  // Both at 0: the latest common time is 0, and it is a real time.
  MustSet(g, "b", "d", 0, Xyz(0, 0, 1));
  const auto ad = g.LookupLatest("a", "d");
  ExpectTranslation(ad, 1, 0, 1);
  EXPECT_EQ(ad->stamp, kTimeZero);
}

TEST(FrameGraphTest, SiblingsComposeThroughTheCommonAncestorOnly) {
  // Frames: w world; r robot; a, b two sensors on r. w->r has data only at 0.5 s: a lookup between
  // a and b never needs it, at a time or for the latest (tf2: links above the common ancestor
  // play no part, in the transform or in the latest common time, which would otherwise be 0.5).
  FrameGraph g;
  MustSet(g, "w", "r", 0.5, Xyz(100, 0, 0, 1.0));
  for (int s = 1; s <= 3; ++s) {
    MustSet(g, "r", "a", s, Xyz(s, 0, 0, 0.1 * s));
    MustSet(g, "r", "b", s, Xyz(0, 2.0 * s, 0, -0.2 * s));
  }
  const auto expected = [](double t) {
    // X_ab = X_ra⁻¹ · X_rb, interpolated linearly in translation and yaw (both change linearly).
    return (Xyz(t, 0, 0, 0.1 * t).inverse() * Xyz(0, 2 * t, 0, -0.2 * t));
  };
  for (const double t : {1.0, 1.5, 2.25, 3.0}) {
    const auto r = g.Lookup("a", "b", S(t));
    const RigidTransform X = expected(t);
    ExpectTranslation(r, X.translation().x(), X.translation().y(), X.translation().z());
    const Eigen::Quaterniond& q = X.rotation().quaternion();
    ExpectQuaternion(r, q.w(), q.x(), q.y(), q.z());
    EXPECT_TRUE(g.CanTransform("b", "a", S(t)).ok());
  }
  const auto latest = g.LookupLatest("a", "b");
  EXPECT_EQ(latest->stamp, S(3));
  const RigidTransform X3 = expected(3);
  ExpectTranslation(latest, X3.translation().x(), X3.translation().y(), X3.translation().z());
  // b one step ahead of a: the latest common time is a's, and b's link is interpolated there.
  MustSet(g, "r", "b", 4, Xyz(0, 8, 0, -0.8));
  const auto behind = g.LookupLatest("b", "a");
  EXPECT_EQ(behind->stamp, S(3));
  const RigidTransform X3_inverse = X3.inverse();
  ExpectTranslation(behind, X3_inverse.translation().x(), X3_inverse.translation().y(), X3_inverse.translation().z());
  // And across the top: w->r is needed now, and only has data at 0.5.
  ExpectError(g.Lookup("w", "a", S(2)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation at time 2.000000, but only time 0.500000 is in the buffer, when "
              "looking up transform from frame [a] to frame [w]",
              ExtrapolationKind::kNoData);
  // Its latest common time does count w->r: 0.5, before b's data.
  ExpectError(g.LookupLatest("w", "b"), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the past.  Requested time 0.500000 but the earliest data is "
              "at time 1.000000, when looking up transform from frame [b] to frame [w]",
              ExtrapolationKind::kPast);
}

TEST(FrameGraphTest, ChainsDeeperThanTheInlineStorageWalkTheSame) {
  // Two branches of 40 links under one root (the walk keeps 32 frames in place, then the heap):
  // leaf to leaf meets at the root, 40 links up on each side.
  FrameGraph g;
  for (int i = 1; i <= 40; ++i) {
    const std::string up_l = i == 1 ? "root" : StrCat("l", std::to_string(i - 1));
    const std::string up_r = i == 1 ? "root" : StrCat("r", std::to_string(i - 1));
    for (int s = 1; s <= 2; ++s) {
      MustSet(g, up_l, StrCat("l", std::to_string(i)), s, Xyz(s, 0, 0));
      MustSet(g, up_r, StrCat("r", std::to_string(i)), s, Xyz(0, s, 0));
    }
  }
  ExpectTranslation(g.Lookup("l40", "r40", S(1.5)), -60, 60, 0);
  ExpectTranslation(g.LookupLatest("l40", "r40"), -80, 80, 0);
  ExpectTranslation(g.Lookup("r40", "l40", S(1)), 40, -40, 0);
  ExpectTranslation(g.Lookup("l5", "l40", S(2)), 70, 0, 0);     // target on the source's chain
  ExpectTranslation(g.LookupLatest("l40", "l5"), -70, 0, 0);     // source on the target's chain
  EXPECT_TRUE(g.CanTransform("l40", "r40", S(1.25)).ok());
  EXPECT_EQ(g.CanTransform("l40", "r40", S(3)).error().extrapolation, ExtrapolationKind::kFuture);
}

TEST(FrameGraphTest, StaticOnlyChainResolvesLatestToTimeZero) {
  FrameGraph g;
  MustSet(g, "a", "b", 7, Xyz(1, 0, 0), true);
  MustSet(g, "b", "c", 9, Xyz(0, 1, 0), true);
  const auto r = g.LookupLatest("a", "c");
  ExpectTranslation(r, 1, 1, 0);
  EXPECT_EQ(r->stamp, kTimeZero);
  // A static edge is valid at any time, and the result carries the requested time.
  const auto r2 = g.Lookup("a", "c", S(123.5));
  ExpectTranslation(r2, 1, 1, 0);
  EXPECT_EQ(r2->stamp, S(123.5));
}

TEST(FrameGraphTest, SameFrameShortcut) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  const auto zz = g.Lookup("zz", "zz", S(5));  // never seen: no validation
  ASSERT_TRUE(zz.ok());
  EXPECT_EQ(zz->stamp, S(5));
  ExpectTranslation(zz, 0, 0, 0);
  EXPECT_EQ(g.LookupLatest("b", "b")->stamp, S(1));
  EXPECT_EQ(g.LookupLatest("a", "a")->stamp, kTimeZero);
  EXPECT_TRUE(g.LookupLatest("", "").ok());
}

TEST(FrameGraphTest, InvalidArgumentTexts) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  ExpectError(g.Lookup("", "b", S(1)), ErrorCode::kInvalidArgument,
              "Invalid argument \"\" passed to lookupTransform argument target_frame - in tf2 frame_ids cannot be empty");
  ExpectError(g.Lookup("/a", "b", S(1)), ErrorCode::kInvalidArgument,
              "Invalid argument \"/a\" passed to lookupTransform argument target_frame - in tf2 frame_ids cannot start "
              "with a '/'");
  ExpectError(g.Lookup("a", "", S(1)), ErrorCode::kInvalidArgument,
              "Invalid argument \"\" passed to lookupTransform argument source_frame - in tf2 frame_ids cannot be empty");
  ExpectError(g.Lookup("a", "nope", S(1)), ErrorCode::kLookup,
              "\"nope\" passed to lookupTransform argument source_frame does not exist. ");
  ExpectError(g.Lookup("nope", "b", S(1)), ErrorCode::kLookup,
              "\"nope\" passed to lookupTransform argument target_frame does not exist. ");
  // The target is checked completely before the source.
  ExpectError(g.Lookup("nope", "", S(1)), ErrorCode::kLookup,
              "\"nope\" passed to lookupTransform argument target_frame does not exist. ");
}

TEST(FrameGraphTest, ParentOnlyFramesExist) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  EXPECT_TRUE(g.FindFrame("a").has_value());
  ExpectTranslation(g.Lookup("b", "a", S(1)), -1, 0, 0);
}

TEST(FrameGraphTest, SingleSampleMustMatchExactly) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  ExpectTranslation(g.Lookup("a", "b", S(1)), 1, 0, 0);
  ExpectError(g.Lookup("a", "b", S(1.5)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation at time 1.500000, but only time 1.000000 is in the buffer, when "
              "looking up transform from frame [b] to frame [a]",
              ExtrapolationKind::kNoData);
}

TEST(FrameGraphTest, FutureAndPastExtrapolationTexts) {
  FrameGraph g;
  MustSet(g, "a", "b", 2, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 3, Xyz(2, 0, 0));
  ExpectError(g.Lookup("a", "b", S(4)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the future.  Requested time 4.000000 but the latest data is at "
              "time 3.000000, when looking up transform from frame [b] to frame [a]",
              ExtrapolationKind::kFuture);
  ExpectError(g.Lookup("a", "b", S(1)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the past.  Requested time 1.000000 but the earliest data is at "
              "time 2.000000, when looking up transform from frame [b] to frame [a]",
              ExtrapolationKind::kPast);
  // Failing on the target's side names the same source and target.
  ExpectError(g.Lookup("b", "a", S(4)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the future.  Requested time 4.000000 but the latest data is at "
              "time 3.000000, when looking up transform from frame [a] to frame [b]",
              ExtrapolationKind::kFuture);
}

TEST(FrameGraphTest, ExtrapolationOnTheTargetsOwnLinkIsIrrelevant) {
  // c -> b -> a, with b's link to a only at 1 s: looking up b <- c at 2 s never needs b's link.
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "b", "c", 2, Xyz(0, 1, 0));
  ExpectTranslation(g.Lookup("b", "c", S(2)), 0, 1, 0);
  ExpectTranslation(g.Lookup("c", "b", S(2)), 0, -1, 0);
}

TEST(FrameGraphTest, ConnectivityText) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "c", "d", 1, Xyz(1, 0, 0));
  const std::string text =
      "Could not find a connection between 'a' and 'd' because they are not part of the same tree.Tf has two or "
      "more unconnected trees.";
  ExpectError(g.Lookup("a", "d", S(1)), ErrorCode::kConnectivity, text);
  ExpectError(g.LookupLatest("a", "d"), ErrorCode::kConnectivity, text);
  ExpectError(g.CanTransform("a", "d", S(1)), ErrorCode::kConnectivity, text);
}

TEST(FrameGraphTest, DisconnectedWithExtrapolationReportsExtrapolation) {
  // Source's link fails and there is no other path: tf2 reports the extrapolation, not connectivity.
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 2, Xyz(1, 0, 0));
  MustSet(g, "c", "d", 1, Xyz(1, 0, 0), true);
  const auto r = g.Lookup("d", "b", S(5));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kExtrapolation);
  EXPECT_EQ(r.error().extrapolation, ExtrapolationKind::kFuture);
}

TEST(FrameGraphTest, LoopThroughHistoryIsReportedAtLookup) {
  // a's parent was c at 1 s and is w from 3 s; c -> a at 1 s is then accepted (no loop through
  // the newest parents), but at 1 s the chain a -> c -> a loops.
  FrameGraph g;
  MustSet(g, "c", "a", 1, Xyz(1, 0, 0));  // ids: a=1, c=2
  MustSet(g, "w", "a", 3, Xyz(1, 0, 0));  // w=3
  MustSet(g, "a", "c", 1, Xyz(1, 0, 0));
  ExpectError(g.Lookup("w", "a", S(1)), ErrorCode::kLookup,
              "The tf tree is invalid because it contains a loop.\nFrame a exists with parent w.\nFrame c exists with "
              "parent a.\n\n");
}

// ------------------------------------------------------------------------------------------ 1.2

TEST(FrameGraphTest, SetValidatesNames) {
  FrameGraph g;
  const auto X = Xyz(1, 0, 0);
  ExpectError(g.Set("", "b", S(1), X, false), ErrorCode::kInvalidArgument,
              "parent frame name \"\" is invalid: frame names must not be empty");
  ExpectError(g.Set("a", "/b", S(1), X, false), ErrorCode::kInvalidArgument,
              "child frame name \"/b\" is invalid: frame names must not start with '/'");
  ExpectError(g.Set("a b", "c", S(1), X, false), ErrorCode::kInvalidArgument,
              "parent frame name \"a b\" is invalid: frame names must not contain whitespace (U+0020 at byte 1)");
  // The tab is shown escaped, so the message itself stays printable.
  ExpectError(g.Set("a", "b\t", S(1), X, false), ErrorCode::kInvalidArgument,
              "child frame name \"b\\x09\" is invalid: frame names must not contain whitespace (U+0009 at byte 1)");
  ExpectError(g.Set("a", "b", S(1), X, false, std::string(kMaxAuthorityBytes + 1, 'x')), ErrorCode::kInvalidArgument,
              StrCat("authority \"", std::string(64, 'x'), "...\" is 257 bytes long; at most 256 are allowed"));
  ExpectError(g.Set("a", "a", S(1), X, false), ErrorCode::kInvalidArgument,
              "cannot set frame \"a\" as its own parent (TF_SELF_TRANSFORM)");
  EXPECT_TRUE(g.Frames().empty());
  EXPECT_FALSE(g.FindFrame("a").has_value());
  EXPECT_TRUE(ValidateFrameName("base_link").ok());
}

TEST(FrameGraphTest, SetRejectsLoopsNamingTheLoop) {
  FrameGraph g;
  MustSet(g, "b", "c", 1, Xyz(1, 0, 0));
  MustSet(g, "c", "a", 1, Xyz(1, 0, 0));
  ExpectError(g.Set("a", "b", S(1), Xyz(1, 0, 0), false), ErrorCode::kInvalidArgument,
              "adding edge a -> b would close the loop b -> c -> a -> b");
  ExpectError(g.Set("c", "b", S(2), Xyz(1, 0, 0), true), ErrorCode::kInvalidArgument,
              "adding edge c -> b would close the loop b -> c -> b");
  // Re-parenting that does not close a loop is fine.
  MustSet(g, "w", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "w", "c", 2, Xyz(1, 0, 0));
}

TEST(FrameGraphTest, SameStampTwiceNewestWins) {
  FrameGraph g;
  MustSet(g, "a", "b", 11, Xyz(11, 0, 0));
  MustSet(g, "a", "b", 11, Xyz(99, 0, 0));
  MustSet(g, "a", "b", 11.5, Xyz(11.5, 0, 0));
  ExpectTranslation(g.Lookup("a", "b", S(11)), 99, 0, 0);
  ExpectTranslation(g.Lookup("a", "b", S(11.25)), 55.25, 0, 0);
  EXPECT_EQ(g.Frames().at(0).sample_count, 2U);
}

TEST(FrameGraphTest, OutOfOrderInsertsAreSorted) {
  FrameGraph g;
  MustSet(g, "a", "b", 3, Xyz(3, 0, 0));
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 2, Xyz(2, 5, 0));
  ExpectTranslation(g.Lookup("a", "b", S(1.5)), 1.5, 2.5, 0);
  ExpectTranslation(g.Lookup("a", "b", S(2.5)), 2.5, 2.5, 0);
}

TEST(FrameGraphTest, OldDataRule) {
  FrameGraph g;  // cache_time 10 s
  MustSet(g, "a", "b", 11.5, Xyz(1, 0, 0));
  ExpectError(g.Set("a", "b", S(1.4), Xyz(1, 0, 0), false, "auth"), ErrorCode::kInvalidArgument,
              "TF_OLD_DATA ignoring data from the past for frame b at time 1.400000 according to authority auth\n"
              "Possible reasons are listed at http://wiki.ros.org/tf/Errors%20explained");
  EXPECT_TRUE(g.Set("a", "b", S(1.5), Xyz(1, 0, 0), false).ok());
  EXPECT_TRUE(g.Set("a", "b", S(1.6), Xyz(1, 0, 0), false).ok());
}

TEST(FrameGraphTest, PruneHappensOnTheNextInsert) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 2, Xyz(2, 0, 0));
  MustSet(g, "a", "b", 12, Xyz(12, 0, 0));
  // Latest was 2 when 12 came in: nothing pruned yet.
  ExpectTranslation(g.Lookup("a", "b", S(1.5)), 1.5, 0, 0);
  MustSet(g, "a", "b", 12.5, Xyz(12.5, 0, 0));  // prunes 1 (1 + 10 < 12), keeps 2
  ExpectError(g.Lookup("a", "b", S(1.5)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the past.  Requested time 1.500000 but the earliest data is at "
              "time 2.000000, when looking up transform from frame [b] to frame [a]",
              ExtrapolationKind::kPast);
  ExpectTranslation(g.Lookup("a", "b", S(7)), 7, 0, 0);
}

TEST(FrameGraphTest, CacheTimeOption) {
  FrameGraph g(FrameGraphOptions{std::chrono::seconds(1)});
  for (int i = 0; i <= 40; ++i) MustSet(g, "a", "b", i * 0.1, Xyz(i * 0.1, 0, 0));
  EXPECT_FALSE(g.Set("a", "b", S(2.9), Xyz(0, 0, 0), false).ok());
  EXPECT_FALSE(g.Lookup("a", "b", S(2.0)).ok());
  ExpectTranslation(g.Lookup("a", "b", S(3.55)), 3.55, 0, 0);
}

TEST(FrameGraphTest, StaticDynamicSwitchReplacesHistory) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0), true);
  MustSet(g, "a", "b", 5, Xyz(5, 0, 0), false);  // static -> dynamic: only this sample
  ExpectTranslation(g.Lookup("a", "b", S(5)), 5, 0, 0);
  ExpectError(g.Lookup("a", "b", S(6)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation at time 6.000000, but only time 5.000000 is in the buffer, when "
              "looking up transform from frame [b] to frame [a]",
              ExtrapolationKind::kNoData);
  MustSet(g, "a", "b", 6, Xyz(6, 0, 0), false);
  MustSet(g, "a", "b", 7, Xyz(2, 0, 0), true);  // dynamic -> static: valid at all times
  ExpectTranslation(g.Lookup("a", "b", S(1000)), 2, 0, 0);
  ExpectTranslation(g.Lookup("a", "b", S(5.5)), 2, 0, 0);
  const auto frames = g.Frames();
  ASSERT_EQ(frames.size(), 1U);
  EXPECT_TRUE(frames[0].is_static);
  EXPECT_EQ(frames[0].latest_stamp, S(7));
  EXPECT_EQ(frames[0].sample_count, 1U);
}

TEST(FrameGraphTest, StaticOverwrite) {
  FrameGraph g;
  MustSet(g, "a", "b", 1, Xyz(1, 0, 0), true);
  MustSet(g, "a", "b", 2, Xyz(3, 0, 0), true);
  ExpectTranslation(g.Lookup("a", "b", S(0.5)), 3, 0, 0);
}

// ------------------------------------------------------------------------------------------ 1.4

TEST(FrameGraphTest, TimeTravelExampleFromReference) {
  FrameGraph g;
  for (int s = 1; s <= 10; ++s) MustSet(g, "world", "robot", s, Xyz(s, 0, 0));
  const auto r = g.Lookup("robot", QueryTime::At(S(5)), "robot", QueryTime::At(S(3)), "world");
  ExpectTranslation(r, -2, 0, 0);
  EXPECT_EQ(r->stamp, S(5));
  const auto r0 = g.Lookup("robot", QueryTime::Latest(), "robot", QueryTime::At(S(3)), "world");
  ExpectTranslation(r0, -7, 0, 0);
  EXPECT_EQ(r0->stamp, S(10));
  ExpectError(g.Lookup("robot", QueryTime::At(S(5)), "robot", QueryTime::At(S(30)), "world"), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the future.  Requested time 30.000000 but the latest data is "
              "at time 10.000000, when looking up transform from frame [robot] to frame [world]",
              ExtrapolationKind::kFuture);
  ExpectError(g.Lookup("robot", QueryTime::At(S(5)), "robot", QueryTime::At(S(3)), "nope"), ErrorCode::kLookup,
              "\"nope\" passed to lookupTransform argument fixed_frame does not exist. ");
  EXPECT_TRUE(g.CanTransform("robot", QueryTime::At(S(5)), "robot", QueryTime::At(S(3)), "world").ok());
  ExpectError(g.CanTransform("robot", QueryTime::At(S(5)), "robot", QueryTime::At(S(3)), "nope"), ErrorCode::kLookup,
              "Invalid frame ID \"nope\" passed to canTransform argument fixed_frame - frame does not exist");
  EXPECT_FALSE(g.CanTransform("robot", QueryTime::At(S(5)), "robot", QueryTime::At(S(30)), "world").ok());
}

// ------------------------------------------------------------------------------------------ 1.5

TEST(FrameGraphTest, CanTransformTexts) {
  FrameGraph g;
  MustSet(g, "a", "b", 2, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 3, Xyz(1, 0, 0));
  EXPECT_TRUE(g.CanTransform("nope", "nope", S(1)).ok());
  EXPECT_TRUE(g.CanTransform("a", "b", S(2.5)).ok());
  EXPECT_TRUE(g.CanTransformLatest("a", "b").ok());
  ExpectError(g.CanTransform("", "b", S(2)), ErrorCode::kInvalidArgument,
              "Invalid frame ID \"\" passed to canTransform argument target_frame - in tf2 frame_ids cannot be empty");
  ExpectError(g.CanTransform("a", "/b", S(2)), ErrorCode::kInvalidArgument,
              "Invalid frame ID \"/b\" passed to canTransform argument source_frame - in tf2 frame_ids cannot start "
              "with a '/'");
  ExpectError(g.CanTransform("a", "nope", S(2)), ErrorCode::kLookup,
              "Invalid frame ID \"nope\" passed to canTransform argument source_frame - frame does not exist");
  ExpectError(g.CanTransform("a", "b", S(4)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the future.  Requested time 4.000000 but the latest data is at "
              "time 3.000000, when looking up transform from frame [b] to frame [a]",
              ExtrapolationKind::kFuture);
}

// ------------------------------------------------------------------------------------------ 1.6

TEST(FrameGraphTest, ClearKeepsStaticAndNames) {
  FrameGraph g;
  MustSet(g, "w", "s", 1, Xyz(1, 0, 0), true);
  MustSet(g, "w", "d", 1, Xyz(2, 0, 0));
  MustSet(g, "w", "d", 2, Xyz(3, 0, 0));
  g.Clear();
  ExpectTranslation(g.Lookup("w", "s", S(5)), 1, 0, 0);
  ExpectError(g.Lookup("w", "d", S(2)), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation at time 2.000000, but only time 0.000000 is in the buffer, when "
              "looking up transform from frame [d] to frame [w]",
              ExtrapolationKind::kNoData);
  ExpectError(g.LookupLatest("w", "d"), ErrorCode::kConnectivity,
              "Could not find a connection between 'w' and 'd' because they are not part of the same tree.Tf has two "
              "or more unconnected trees.");
  EXPECT_TRUE(g.FindFrame("d").has_value());
  // New data after a clear is accepted at any time (no old-data rule against cleared history).
  MustSet(g, "w", "d", 0.5, Xyz(4, 0, 0));
  ExpectTranslation(g.LookupLatest("w", "d"), 4, 0, 0);
}

TEST(FrameGraphTest, FramesListsFramesWithDataSortedByName) {
  FrameGraph g;
  MustSet(g, "w", "z", 1, Xyz(1, 0, 0), false);
  MustSet(g, "w", "z", 2, Xyz(1, 0, 0));
  MustSet(g, "z", "b", 3, Xyz(1, 0, 0), true);
  const auto frames = g.Frames();
  ASSERT_EQ(frames.size(), 2U);
  EXPECT_EQ(frames[0].name, "b");
  EXPECT_EQ(frames[0].parent, "z");
  EXPECT_TRUE(frames[0].is_static);
  EXPECT_EQ(frames[1].name, "z");
  EXPECT_EQ(frames[1].parent, "w");
  EXPECT_FALSE(frames[1].is_static);
  EXPECT_EQ(frames[1].latest_stamp, S(2));
  EXPECT_EQ(frames[1].oldest_stamp, S(1));
  EXPECT_EQ(frames[1].sample_count, 2U);
  EXPECT_EQ(frames[1].authority, "test");
  const auto w = g.FindFrame("w");
  const auto z = g.FindFrame("z");
  ASSERT_TRUE(w && z);
  EXPECT_NE(*w, *z);
  EXPECT_NE(*w, kNoFrame);
}

/// A steady clock the test moves by hand, for FrameGraphOptions::arrival_clock.
struct FakeClock {
  std::shared_ptr<SteadyTime> now = std::make_shared<SteadyTime>(SteadyTime() + std::chrono::hours(1));
  std::function<SteadyTime()> Function() const {
    return [now = now] { return *now; };
  }
  void Advance(Duration d) const { *now += d; }
};

TEST(FrameGraphTest, RemoveStaleFramesMeasuresSilenceInArrivalTime) {
  FakeClock clock;
  FrameGraph g(FrameGraphOptions{.arrival_clock = clock.Function()});
  MustSet(g, "w", "old", 1, Xyz(1, 0, 0));
  MustSet(g, "w", "fixed", 1, Xyz(3, 0, 0), true);
  MustSet(g, "old", "kid", 9, Xyz(1, 0, 0));
  clock.Advance(std::chrono::seconds(4));
  MustSet(g, "w", "new", 9, Xyz(2, 0, 0));
  MustSet(g, "old", "kid", 10, Xyz(1, 0, 0));  // kid keeps talking; old has been silent for 4 s
  clock.Advance(std::chrono::seconds(2));
  // old: silent 6 s > 5 s. new and kid: 2 s. fixed: static, never expires.
  EXPECT_EQ(g.RemoveStaleFrames(*clock.now, std::chrono::seconds(5)), 1U);
  EXPECT_FALSE(g.FindFrame("old").has_value());
  ExpectError(g.LookupLatest("w", "old"), ErrorCode::kLookup,
              "\"old\" passed to lookupTransform argument source_frame does not exist. ");
  ExpectTranslation(g.LookupLatest("w", "new"), 2, 0, 0);
  ExpectTranslation(g.LookupLatest("w", "fixed"), 3, 0, 0);
  // The orphan's chain now ends at the removed frame.
  EXPECT_EQ(g.Lookup("w", "kid", S(9)).error().code, ErrorCode::kConnectivity);
  // The name can come back, with a new id.
  MustSet(g, "w", "old", 11, Xyz(5, 0, 0));
  ExpectTranslation(g.LookupLatest("w", "old"), 5, 0, 0);
  EXPECT_EQ(g.Frames().size(), 4U);  // old, new, fixed, kid (w is parent-only)
  // Silent for exactly the horizon is not silent for longer than it: old (set 5 s ago) stays.
  clock.Advance(std::chrono::seconds(5));
  EXPECT_EQ(g.RemoveStaleFrames(*clock.now, std::chrono::seconds(5)), 2U);  // new and kid, silent 7 s
  EXPECT_TRUE(g.FindFrame("old").has_value());
  EXPECT_FALSE(g.FindFrame("new").has_value());
  EXPECT_FALSE(g.FindFrame("kid").has_value());
}

TEST(FrameGraphTest, SimTimeFramesStayWhileFedAndFutureStampedOnesGoWhenSilent) {
  // Issue 11 §7: expiry used to compare stamps with the wall clock, so a frame in simulated time
  // (stamps near 100 s) vanished at once, and one stamped far in the future never did.
  FakeClock clock;
  FrameGraph g(FrameGraphOptions{.arrival_clock = clock.Function()});
  const double kFuture = 4e9;  // year 2096
  MustSet(g, "w", "future", kFuture, Xyz(1, 0, 0));
  for (int i = 0; i < 10; ++i) {
    MustSet(g, "w", "sim", 100 + 0.1 * i, Xyz(i, 0, 0));
    clock.Advance(std::chrono::seconds(1));
    EXPECT_EQ(g.RemoveStaleFrames(*clock.now, std::chrono::seconds(2)), i == 2 ? 1U : 0U) << i;  // future, once
    EXPECT_TRUE(g.FindFrame("sim").has_value()) << i;
  }
  EXPECT_FALSE(g.FindFrame("future").has_value());
  ExpectTranslation(g.LookupLatest("w", "sim"), 9, 0, 0);
  EXPECT_EQ(g.LookupLatest("w", "sim")->stamp, S(100.9));
  // Silent for longer than the horizon: gone, whatever its stamps.
  clock.Advance(std::chrono::seconds(2));
  EXPECT_EQ(g.RemoveStaleFrames(*clock.now, std::chrono::seconds(2)), 1U);
  EXPECT_FALSE(g.FindFrame("sim").has_value());
}

TEST(FrameGraphTest, RemoveStaleFramesDropsClearedDynamicFrames) {
  FakeClock clock;
  FrameGraph g(FrameGraphOptions{.arrival_clock = clock.Function()});
  MustSet(g, "w", "d", 1, Xyz(1, 0, 0));
  MustSet(g, "w", "s", 1, Xyz(1, 0, 0), true);
  g.Clear();
  EXPECT_EQ(g.RemoveStaleFrames(*clock.now, std::chrono::hours(1)), 1U);
  EXPECT_FALSE(g.FindFrame("d").has_value());
  EXPECT_TRUE(g.FindFrame("s").has_value());
}

TEST(FrameGraphTest, ArrivalClockDefaultsToTheSteadyClock) {
  FrameGraph g;
  MustSet(g, "w", "a", 1, Xyz(1, 0, 0));  // stamped 1970: stamps do not matter
  EXPECT_EQ(g.RemoveStaleFrames(std::chrono::steady_clock::now(), std::chrono::minutes(1)), 0U);
  EXPECT_EQ(g.RemoveStaleFrames(std::chrono::steady_clock::now() + std::chrono::minutes(2), std::chrono::minutes(1)),
            1U);
}

TEST(FrameGraphTest, ManyFramesGrowTheNameTable) {
  FrameGraph g;
  for (int i = 0; i < 300; ++i) MustSet(g, i == 0 ? "root" : StrCat("f", std::to_string(i - 1)), StrCat("f", std::to_string(i)), 1, Xyz(1, 0, 0));
  ExpectTranslation(g.Lookup("root", "f299", S(1)), 300, 0, 0);
  ExpectTranslation(g.LookupLatest("f100", "f199"), 99, 0, 0);
  EXPECT_EQ(g.Frames().size(), 300U);
}

TEST(FrameGraphTest, LongHistoryGrowsAndWrapsTheRing) {
  FrameGraph g(FrameGraphOptions{std::chrono::seconds(2)});
  for (int i = 0; i < 5000; ++i) MustSet(g, "a", "b", i * 0.01, Xyz(i * 0.01, -i * 0.02, 1));
  for (double t : {48.0, 48.005, 49.5, 49.99}) ExpectTranslation(g.Lookup("a", "b", S(t)), t, -2 * t, 1);
  EXPECT_FALSE(g.Lookup("a", "b", S(40)).ok());
}

}  // namespace
}  // namespace framegraph::core

namespace framegraph::core {
namespace {

// max_frames bounds the frames the graph holds at once (the server's limits.max_frames): a Set
// that would create one more is refused naming the limit, updates of existing frames go on, and
// a frame removed by expiry makes room again.
TEST(FrameGraphLimitsTest, MaxFramesRefusesNewFramesOnlyAndExpiryMakesRoom) {
  SteadyTime now{};
  FrameGraphOptions options;
  options.max_frames = 3;
  options.arrival_clock = [&now] { return now; };
  FrameGraph graph(options);
  ASSERT_TRUE(graph.Set("map", "odom", FromSeconds(1), RigidTransform(), true).ok());
  ASSERT_TRUE(graph.Set("odom", "base", FromSeconds(1), RigidTransform(), false).ok());
  const Status refused = graph.Set("base", "laser", FromSeconds(1), RigidTransform(), false);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::kInvalidArgument);
  EXPECT_THAT(refused.error().message, ::testing::HasSubstr("max_frames 3"));
  EXPECT_THAT(refused.error().message, ::testing::HasSubstr("\"laser\""));
  // map, odom and base count toward the limit; Frames() lists the two with a parent, as tf2 does.
  EXPECT_EQ(graph.Frames().size(), 2u);
  // An existing frame still takes new samples.
  EXPECT_TRUE(graph.Set("odom", "base", FromSeconds(2), RigidTransform(), false).ok());
  // base goes silent and expires; then there is room for laser.
  now += std::chrono::seconds(100);
  ASSERT_TRUE(graph.Set("map", "odom", FromSeconds(3), RigidTransform(), true).ok());
  EXPECT_GE(graph.RemoveStaleFrames(now, std::chrono::seconds(10)), 1u);
  EXPECT_TRUE(graph.Set("odom", "laser", FromSeconds(3), RigidTransform(), false).ok());
}

}  // namespace
}  // namespace framegraph::core
