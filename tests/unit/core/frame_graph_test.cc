// FrameGraph: every tf2 behaviour of shared/design/TF2_REFERENCE.md §1.2-1.7 (ROS 2 flavour).
// Expected values are hand-computed or taken from the reference's confirmed tables.
#include "framegraph/core/frame_graph.h"

#include <cmath>
#include <limits>
#include <vector>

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
  const auto latest = g.Lookup("a", "b", kTimeZero);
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
  const auto latest = g.Lookup("w", "c", kTimeZero);
  ExpectTranslation(latest, 14, 0, 0);
  EXPECT_EQ(latest->stamp, S(4));
}

TEST(FrameGraphTest, LatestCommonTimeExampleFromReference) {
  FrameGraph g;
  for (int s = 1; s <= 10; ++s) MustSet(g, "a", "b", s, Xyz(s, 0, 0));
  for (int s = 1; s <= 5; ++s) MustSet(g, "b", "c", s, Xyz(0, s, 0));
  for (int s = 3; s <= 8; ++s) MustSet(g, "a", "d", s, Xyz(0, 0, s));
  const auto ac = g.Lookup("a", "c", kTimeZero);
  EXPECT_EQ(ac->stamp, S(5));
  ExpectTranslation(ac, 5, 5, 0);
  const auto cd = g.Lookup("c", "d", kTimeZero);
  EXPECT_EQ(cd->stamp, S(5));
  ExpectTranslation(cd, -5, -5, 5);
  // Target as the direct parent, and source as an ancestor of the target.
  EXPECT_EQ(g.Lookup("b", "c", kTimeZero)->stamp, S(5));
  EXPECT_EQ(g.Lookup("c", "a", kTimeZero)->stamp, S(5));
  EXPECT_EQ(g.Lookup("d", "b", kTimeZero)->stamp, S(8));
}

TEST(FrameGraphTest, StaticOnlyChainResolvesLatestToTimeZero) {
  FrameGraph g;
  MustSet(g, "a", "b", 7, Xyz(1, 0, 0), true);
  MustSet(g, "b", "c", 9, Xyz(0, 1, 0), true);
  const auto r = g.Lookup("a", "c", kTimeZero);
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
  EXPECT_EQ(g.Lookup("b", "b", kTimeZero)->stamp, S(1));
  EXPECT_EQ(g.Lookup("a", "a", kTimeZero)->stamp, kTimeZero);
  EXPECT_TRUE(g.Lookup("", "", kTimeZero).ok());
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
  ExpectError(g.Lookup("a", "d", kTimeZero), ErrorCode::kConnectivity, text);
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
              "parent frame name \"a b\" is invalid: frame names must not contain whitespace");
  ExpectError(g.Set("a", "b\t", S(1), X, false), ErrorCode::kInvalidArgument,
              "child frame name \"b\t\" is invalid: frame names must not contain whitespace");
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
  const auto r = g.Lookup("robot", S(5), "robot", S(3), "world");
  ExpectTranslation(r, -2, 0, 0);
  EXPECT_EQ(r->stamp, S(5));
  const auto r0 = g.Lookup("robot", kTimeZero, "robot", S(3), "world");
  ExpectTranslation(r0, -7, 0, 0);
  EXPECT_EQ(r0->stamp, S(10));
  ExpectError(g.Lookup("robot", S(5), "robot", S(30), "world"), ErrorCode::kExtrapolation,
              "Lookup would require extrapolation into the future.  Requested time 30.000000 but the latest data is "
              "at time 10.000000, when looking up transform from frame [robot] to frame [world]",
              ExtrapolationKind::kFuture);
  ExpectError(g.Lookup("robot", S(5), "robot", S(3), "nope"), ErrorCode::kLookup,
              "\"nope\" passed to lookupTransform argument fixed_frame does not exist. ");
  EXPECT_TRUE(g.CanTransform("robot", S(5), "robot", S(3), "world").ok());
  ExpectError(g.CanTransform("robot", S(5), "robot", S(3), "nope"), ErrorCode::kLookup,
              "Invalid frame ID \"nope\" passed to canTransform argument fixed_frame - frame does not exist");
  EXPECT_FALSE(g.CanTransform("robot", S(5), "robot", S(30), "world").ok());
}

// ------------------------------------------------------------------------------------------ 1.5

TEST(FrameGraphTest, CanTransformTexts) {
  FrameGraph g;
  MustSet(g, "a", "b", 2, Xyz(1, 0, 0));
  MustSet(g, "a", "b", 3, Xyz(1, 0, 0));
  EXPECT_TRUE(g.CanTransform("nope", "nope", S(1)).ok());
  EXPECT_TRUE(g.CanTransform("a", "b", S(2.5)).ok());
  EXPECT_TRUE(g.CanTransform("a", "b", kTimeZero).ok());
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
  ExpectError(g.Lookup("w", "d", kTimeZero), ErrorCode::kConnectivity,
              "Could not find a connection between 'w' and 'd' because they are not part of the same tree.Tf has two "
              "or more unconnected trees.");
  EXPECT_TRUE(g.FindFrame("d").has_value());
  // New data after a clear is accepted at any time (no old-data rule against cleared history).
  MustSet(g, "w", "d", 0.5, Xyz(4, 0, 0));
  ExpectTranslation(g.Lookup("w", "d", kTimeZero), 4, 0, 0);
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

TEST(FrameGraphTest, RemoveStaleFrames) {
  FrameGraph g;
  MustSet(g, "w", "old", 1, Xyz(1, 0, 0));
  MustSet(g, "w", "new", 9, Xyz(2, 0, 0));
  MustSet(g, "w", "fixed", 1, Xyz(3, 0, 0), true);
  MustSet(g, "old", "kid", 9, Xyz(1, 0, 0));
  EXPECT_EQ(g.RemoveStaleFrames(S(10), std::chrono::seconds(5)), 1U);
  EXPECT_FALSE(g.FindFrame("old").has_value());
  ExpectError(g.Lookup("w", "old", kTimeZero), ErrorCode::kLookup,
              "\"old\" passed to lookupTransform argument source_frame does not exist. ");
  ExpectTranslation(g.Lookup("w", "new", kTimeZero), 2, 0, 0);
  ExpectTranslation(g.Lookup("w", "fixed", kTimeZero), 3, 0, 0);
  // The orphan's chain now ends at the removed frame.
  EXPECT_EQ(g.Lookup("w", "kid", S(9)).error().code, ErrorCode::kConnectivity);
  // The name can come back, with a new id.
  MustSet(g, "w", "old", 11, Xyz(5, 0, 0));
  ExpectTranslation(g.Lookup("w", "old", kTimeZero), 5, 0, 0);
  EXPECT_EQ(g.Frames().size(), 4U);  // old, new, fixed, kid (w is parent-only)
}

TEST(FrameGraphTest, ManyFramesGrowTheNameTable) {
  FrameGraph g;
  for (int i = 0; i < 300; ++i) MustSet(g, i == 0 ? "root" : StrCat("f", std::to_string(i - 1)), StrCat("f", std::to_string(i)), 1, Xyz(1, 0, 0));
  ExpectTranslation(g.Lookup("root", "f299", S(1)), 300, 0, 0);
  ExpectTranslation(g.Lookup("f100", "f199", kTimeZero), 99, 0, 0);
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
