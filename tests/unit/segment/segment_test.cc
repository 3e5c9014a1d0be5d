// The frame-graph segment (core/segment.h) over plain memory: a FrameGraph mirrors into it, and a
// SegmentView must answer every read exactly as core::Execute against the graph does (compared as
// the JSON lines `framegraph batch` prints), refuse what it cannot answer exactly, and never give
// a torn answer while the writer runs.
#include "framegraph/core/segment.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <new>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "framegraph/client/json_codec.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "segment_layout.h"  // core/src: the slot layout, to stop a writer mid-write

namespace framegraph {
namespace {

using core::QueryTime;
using core::Reply;
using core::Request;

/// Zeroed, 64-byte aligned memory, as a fresh shared-memory object is.
struct Memory {
  explicit Memory(std::size_t n) : bytes(n), p(static_cast<std::byte*>(::operator new(n, std::align_val_t{64}))) {
    std::memset(p, 0, n);
  }
  ~Memory() { ::operator delete(p, std::align_val_t{64}); }
  Memory(const Memory&) = delete;
  Memory& operator=(const Memory&) = delete;
  std::size_t bytes;
  std::byte* p;
};

/// A graph mirrored into a segment, and a view of that segment.
struct Mirrored {
  explicit Mirrored(core::SegmentCapacity capacity = {64, 64, 256}, core::Duration cache = std::chrono::seconds(10))
      : memory(*core::SegmentBytes(capacity)),
        writer(memory.p, memory.bytes, capacity, 42, cache),
        graph(Options(cache, &writer)),
        view(*core::SegmentView::Open(memory.p, memory.bytes)) {}

  static core::FrameGraphOptions Options(core::Duration cache, core::SegmentWriter* w) {
    core::FrameGraphOptions o;
    o.cache_time = cache;
    o.segment = w;
    return o;
  }

  Reply Set(const std::string& line) { return core::Execute(graph, *client::ParseRequestLine(line)); }
  /// The reply both give, after checking they are the same (and, for a plain lookup, that the
  /// segment's direct path gives the graph's direct answer: SameDirect).
  std::string Same(const Request& r) {
    const std::string direct = client::FormatReply(core::Execute(graph, r));
    const std::optional<Reply> from_segment = view.Execute(r);
    EXPECT_TRUE(from_segment.has_value()) << direct;
    if (!from_segment) return direct;
    EXPECT_EQ(client::FormatReply(*from_segment), direct);
    SameDirect(r, direct);
    return direct;
  }
  /// For a lookup without time travel: SegmentView::Lookup (and LookupLatest, Lookup(TimePoint))
  /// gives exactly FrameGraph's Lookup / LookupLatest result, bit for bit, and with Execute's
  /// checks around it (CheckLookupQuery, LookupReplyFrom) Execute's reply `executed`.
  void SameDirect(const Request& r, const std::string& executed) {
    const auto* l = std::get_if<core::LookupRequest>(&r);
    if (l == nullptr || l->query.time_travel) return;
    ++direct_compared;
    const core::TransformQuery& q = l->query;
    const QueryTime when = QueryTime::FromEdge(q.time);
    const std::optional<core::Result<core::StampedTransform>> from_segment = view.Lookup(q.target, q.source, when);
    ASSERT_TRUE(from_segment.has_value()) << executed;
    ExpectSameResult(*from_segment, graph.Lookup(q.target, q.source, when));
    if (when.is_latest()) {
      ExpectSameResult(*view.LookupLatest(q.target, q.source), graph.LookupLatest(q.target, q.source));
    } else {
      ExpectSameResult(*view.Lookup(q.target, q.source, q.time), graph.Lookup(q.target, q.source, q.time));
    }
    const Reply reply = core::CheckLookupQuery(q).ok() ? core::LookupReplyFrom(*from_segment)
                                                       : Reply(core::CheckLookupQuery(q).error());
    EXPECT_EQ(client::FormatReply(reply), executed);
  }
  static void ExpectSameResult(const core::Result<core::StampedTransform>& a,
                               const core::Result<core::StampedTransform>& b) {
    ASSERT_EQ(a.ok(), b.ok());
    if (!a.ok()) {
      EXPECT_EQ(a.error(), b.error());
      return;
    }
    EXPECT_EQ(a->stamp, b->stamp);
    const Eigen::Quaterniond& qa = a->X_target_source.rotation().quaternion();
    const Eigen::Quaterniond& qb = b->X_target_source.rotation().quaternion();
    EXPECT_EQ(qa.coeffs(), qb.coeffs());  // the same walk over the same samples: the same bits
    EXPECT_EQ(a->X_target_source.translation(), b->X_target_source.translation());
  }
  std::string Same(const std::string& line) { return Same(*client::ParseRequestLine(line)); }

  Memory memory;
  core::SegmentWriter writer;
  core::FrameGraph graph;
  core::SegmentView view;
  int direct_compared = 0;  ///< lookups SameDirect compared
};

Request LookupAt(const std::string& target, const std::string& source, double t) {
  core::LookupRequest r;
  r.query.target = target;
  r.query.source = source;
  r.query.time = core::TimePoint(std::chrono::nanoseconds(static_cast<std::int64_t>(t * 1e9)));
  return r;
}

TEST(SegmentTest, Tf2ScenarioFileGivesTheSameRepliesAsTheGraph) {
  std::ifstream in(FRAMEGRAPH_TEST_DATA_DIR "/batch/tf2_semantics.in.jsonl");
  ASSERT_TRUE(in) << "scenario file missing";
  Mirrored m({256, 64, 1024});
  std::string line;
  int reads = 0;
  while (std::getline(in, line)) {
    client::ParsedLine parsed = client::ParseLine(line);
    if (!parsed.request.ok()) continue;
    if (!core::IsReadOnly(*parsed.request)) {
      (void)core::Execute(m.graph, *parsed.request);
      continue;
    }
    const std::string direct = client::FormatReply(core::Execute(m.graph, *parsed.request));
    const std::optional<Reply> shm = m.view.Execute(*parsed.request);
    ASSERT_TRUE(shm.has_value()) << line;
    EXPECT_EQ(client::FormatReply(*shm), direct) << line;
    m.SameDirect(*parsed.request, direct);
    ++reads;
  }
  EXPECT_GE(reads, 39);  // every read of the file
  EXPECT_GE(m.direct_compared, 15);  // its plain lookups, latest and at a time, answers and errors
}

TEST(SegmentTest, RandomTreesGiveTheSameReplies) {
  std::mt19937 rng(7);
  Mirrored m({64, 64, 256});
  const std::vector<std::string> names = {"map", "odom", "base", "laser", "cam", "arm", "tool", "other", "x"};
  std::uniform_int_distribution<std::size_t> pick(0, names.size() - 1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_real_distribution<double> when(0, 20);
  for (int i = 0; i < 400; ++i) {
    const std::size_t c = pick(rng);
    const std::size_t p = c == 0 ? 1 : pick(rng) % c;  // parents before children: mostly a tree
    const bool is_static = i % 13 == 0;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  R"({"op":"set","parent":"%s","child":"%s","stamp":%.3f,"static":%s,)"
                  R"("translation":{"x":%.4f,"y":%.4f,"z":%.4f},"rotation":{"w":%.4f,"x":%.4f,"y":%.4f,"z":%.4f}})",
                  names[p].c_str(), names[c].c_str(), when(rng), is_static ? "true" : "false", u(rng), u(rng), u(rng),
                  1.5 + u(rng), u(rng), u(rng), u(rng));
    (void)m.Set(buf);
  }
  int compared = 0;
  for (const auto& a : names) {
    for (const auto& b : names) {
      for (double t : {0.0, 0.5, 3.25, 10.0, 19.999, 25.0}) {
        m.Same(LookupAt(a, b, t));
        core::CanTransformRequest c;
        c.query.target = a;
        c.query.source = b;
        c.query.time = core::TimePoint(std::chrono::nanoseconds(static_cast<std::int64_t>(t * 1e9)));
        m.Same(Request(c));
        core::LookupRequest tt;
        tt.query = c.query;
        tt.query.time_travel = core::TimeTravel{core::TimePoint(std::chrono::seconds(4)), "map"};
        m.Same(Request(tt));
        compared += 3;
      }
    }
  }
  m.Same(R"({"op":"frames"})");
  m.Same(R"({"op":"lookup","target":"","source":"map"})");
  m.Same(R"({"op":"lookup","target":"/map","source":"odom"})");
  m.Same(R"({"op":"can_transform","target":"nope","source":"map"})");
  m.Same(R"({"op":"transform_point","target":"map","source":"laser","point":{"x":1,"y":2,"z":3}})");
  EXPECT_GT(compared, 1000);
  EXPECT_GT(m.direct_compared, 450);  // every LookupAt above (times 0.0: the latest)
}

TEST(SegmentTest, ClearAndExpiryAreMirrored) {
  Mirrored m;
  (void)m.Set(R"({"op":"set","parent":"map","child":"odom","stamp":1})");
  (void)m.Set(R"({"op":"set","parent":"odom","child":"base","stamp":1})");
  (void)m.Set(R"({"op":"set","parent":"base","child":"laser","stamp":1,"static":true})");
  m.Same(R"({"op":"lookup","target":"map","source":"laser"})");
  m.graph.Clear();
  EXPECT_NE(m.Same(R"({"op":"lookup","target":"map","source":"laser"})").find("\"ok\":false"), std::string::npos);
  m.Same(R"({"op":"frames"})");
  // Cleared dynamic frames are stale: removed, then unknown; the static one stays.
  EXPECT_EQ(m.graph.RemoveStaleFrames(std::chrono::steady_clock::now(), std::chrono::hours(1)), 2U);
  m.Same(R"({"op":"lookup","target":"map","source":"laser"})");
  m.Same(R"({"op":"lookup","target":"base","source":"laser"})");
  m.Same(R"({"op":"frames"})");
  // Back again: a new slot, as a new id in the graph.
  (void)m.Set(R"({"op":"set","parent":"map","child":"odom","stamp":2})");
  (void)m.Set(R"({"op":"set","parent":"odom","child":"base","stamp":2})");
  m.Same(R"({"op":"lookup","target":"map","source":"laser"})");
  m.Same(R"({"op":"frames"})");
}

TEST(SegmentTest, AReadOfARingThatStaysTornIsRefusedAfterBoundedRetries) {
  Mirrored m;
  (void)m.Set(R"({"op":"set","parent":"map","child":"odom","stamp":1})");
  const Request r = *client::ParseRequestLine(R"({"op":"lookup","target":"map","source":"odom"})");
  ASSERT_TRUE(m.view.Execute(r).has_value());
  // odom is slot 1 (the child is placed first).
  const core::internal::SegmentGeometry g = core::internal::GeometryFor({64, 64, 256});
  auto* slot = reinterpret_cast<core::internal::SlotHead*>(m.memory.p + g.slots_offset);
  std::atomic<std::uint64_t>* seq = &slot->seq;
  ASSERT_EQ(seq->load(), 2U);  // one write: 0 → 1 → 2
  seq->store(3);  // a writer stopped mid-write
  EXPECT_FALSE(m.view.Execute(r).has_value());
  seq->store(4);
  EXPECT_TRUE(m.view.Execute(r).has_value());
}

TEST(SegmentTest, ReadersNeverSeeATornSampleWhileTheWriterRuns) {
  // Each sample of b in a has x = y = z = its stamp in seconds, so an interpolated lookup at t must
  // give exactly t on every axis: a torn read mixing two samples' fields would not.
  Mirrored m({8, 16, 64}, std::chrono::seconds(2));
  std::atomic<bool> stop{false};
  std::atomic<std::int64_t> newest_ms{0};
  std::thread writer([&] {
    for (std::int64_t ms = 1; !stop.load(); ++ms) {
      const double s = static_cast<double>(ms) / 1000;
      ASSERT_TRUE(m.graph
                      .Set("a", "b", core::TimePoint(std::chrono::milliseconds(ms)),
                           *core::RigidTransform::Make(core::Rotation(), Eigen::Vector3d(s, s, s)), false)
                      .ok());
      newest_ms.store(ms);
    }
  });
  std::uint64_t answered = 0;
  std::uint64_t refused = 0;
  std::uint64_t wrong = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(700);
  while (std::chrono::steady_clock::now() < end) {
    const std::int64_t top = newest_ms.load();
    if (top < 20) continue;
    const double t = (static_cast<double>(top) - 10.5) / 1000;
    const std::optional<Reply> r = m.view.Execute(LookupAt("a", "b", t));
    if (!r) {
      ++refused;
      continue;
    }
    const auto* lookup = std::get_if<core::LookupReply>(&*r);
    if (lookup == nullptr) continue;  // pruned meanwhile: an honest extrapolation error
    const Eigen::Vector3d p = lookup->transform.X_target_source.translation();
    // The time the lookup asked, as LookupAt made it (truncated to whole ns), which the reply's
    // stamp echoes: at tens of seconds, rounding t instead would differ by 1 ns.
    const double want = static_cast<double>(lookup->transform.stamp.time_since_epoch().count()) / 1e9;
    const bool stamp_echoed = lookup->transform.stamp.time_since_epoch().count() == static_cast<std::int64_t>(t * 1e9);
    if (!stamp_echoed || std::abs(p.x() - want) > 1e-9 || std::abs(p.y() - want) > 1e-9 || std::abs(p.z() - want) > 1e-9) {
      ++wrong;
    }
    ++answered;
  }
  stop.store(true);
  writer.join();
  EXPECT_EQ(wrong, 0U);
  EXPECT_GT(answered, 1000U);
  EXPECT_LT(refused, answered / 10 + 10);
}

TEST(SegmentTest, ReadersNeverSeeAHalfRewrittenSample) {
  // The writer rewrites the sample at one stamp (the newer value replaces it) with x = y = z = v for
  // ever-changing v; a reader at exactly that stamp must always see three equal axes.
  Mirrored m({8, 16, 64});
  (void)m.Set(R"({"op":"set","parent":"a","child":"b","stamp":1})");
  (void)m.Set(R"({"op":"set","parent":"a","child":"b","stamp":2})");
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (int i = 0; !stop.load(); ++i) {
      const double v = i % 2 == 0 ? 1.0 + i : -1.0 - i;
      ASSERT_TRUE(m.graph
                      .Set("a", "b", core::TimePoint(std::chrono::seconds(2)),
                           *core::RigidTransform::Make(core::Rotation(), Eigen::Vector3d(v, v, v)), false)
                      .ok());
    }
  });
  std::uint64_t answered = 0;
  std::uint64_t wrong = 0;
  const Request r = LookupAt("a", "b", 2);
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (std::chrono::steady_clock::now() < end) {
    const std::optional<Reply> reply = m.view.Execute(r);
    if (!reply) continue;
    const auto& p = std::get<core::LookupReply>(*reply).transform.X_target_source.translation();
    if (p.x() != p.y() || p.y() != p.z()) ++wrong;
    ++answered;
  }
  stop.store(true);
  writer.join();
  EXPECT_EQ(wrong, 0U);
  EXPECT_GT(answered, 1000U);
}

TEST(SegmentTest, AFullSegmentRefusesTheFrameAndSendsReadersToTheService) {
  Mirrored m({3, 8, 64});
  (void)m.Set(R"({"op":"set","parent":"a","child":"b","stamp":1})");
  (void)m.Set(R"({"op":"set","parent":"b","child":"c","stamp":1})");
  EXPECT_TRUE(m.view.complete());
  m.Same(R"({"op":"lookup","target":"a","source":"c"})");
  (void)m.Set(R"({"op":"set","parent":"c","child":"d","stamp":1})");  // a 4th frame: no slot
  EXPECT_EQ(m.writer.frames_refused(), 1U);
  EXPECT_FALSE(m.view.complete());
  EXPECT_FALSE(m.view.Execute(*client::ParseRequestLine(R"({"op":"lookup","target":"a","source":"d"})")).has_value());
  // The graph has it: the service answers it.
  EXPECT_EQ(m.Set(R"({"op":"lookup","target":"a","source":"d"})").index(), 2U);
}

TEST(SegmentTest, ATruncatedRingAnswersItsWindowAndRefusesOlderTimes) {
  Mirrored m({8, 4, 64});
  for (int s = 1; s <= 8; ++s) {
    (void)m.Set(R"({"op":"set","parent":"a","child":"b","stamp":)" + std::to_string(s) +
                R"(,"translation":{"x":)" + std::to_string(s) + R"(,"y":0,"z":0}})");
  }
  EXPECT_EQ(m.writer.history_truncations(), 4U);
  m.Same(LookupAt("a", "b", 6.5));
  m.Same(LookupAt("a", "b", 0));
  EXPECT_FALSE(m.view.Execute(LookupAt("a", "b", 2.5)).has_value());
  EXPECT_FALSE(m.view.Execute(*client::ParseRequestLine(R"({"op":"frames"})")).has_value());
}

TEST(SegmentTest, OpenRefusesWhatIsNotAValidSegment) {
  Mirrored m;
  EXPECT_FALSE(core::SegmentView::Open(m.memory.p, 100).ok());
  EXPECT_FALSE(core::SegmentView::Open(m.memory.p, m.memory.bytes - 64).ok());  // shorter than declared
  std::vector<std::byte> copy(m.memory.p, m.memory.p + m.memory.bytes);
  copy[0] = std::byte{0};
  core::Result<core::SegmentView> bad = core::SegmentView::Open(copy.data(), copy.size());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("magic"), std::string::npos);
}

TEST(SegmentTest, SetsAreNotAnsweredFromTheSegment) {
  Mirrored m;
  EXPECT_FALSE(m.view.Execute(*client::ParseRequestLine(R"({"op":"set","parent":"a","child":"b","stamp":1})")));
  EXPECT_FALSE(core::SegmentBytes({0, 8, 8}).ok());
  EXPECT_FALSE(core::SegmentBytes({8, 6, 8}).ok());
}

}  // namespace
}  // namespace framegraph
