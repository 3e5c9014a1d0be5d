// RequestView (transport/src/wire_view.h) against Cyclone's own CDR code: requests serialized by
// Cyclone's serializer from the IDL's type description, read in place by the view and deserialised
// by Cyclone, give FromWire the same ops. What the view does not read (other op kinds, more than
// kMaxOps ops, another encoding, truncated bytes) it refuses, so Cyclone deserialises it as before.
#include <array>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include "framegraph.h"
#include "wire_view.h"

namespace framegraph::transport {
namespace {

/// Cyclone's XCDR1 little-endian serialization of `sample` (of type `desc`), with its
/// encapsulation header.
std::vector<unsigned char> Serialize(const void* sample, const dds_topic_descriptor_t& desc) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 1);  // XCDR1
  dds_stream_write(&os, static_cast<const char*>(sample), desc.m_ops);
  std::vector<unsigned char> out(4 + std::size_t{os.m_index}, 0);
  out[1] = 0x01;  // CDR_LE: 0x00 0x01, then two option bytes
  std::memcpy(out.data() + 4, os.m_buffer, os.m_index);
  dds_ostream_fini(&os);
  return out;
}
std::vector<unsigned char> Serialize(const framegraph_wire_Request& r) { return Serialize(&r, framegraph_wire_Request_desc); }
std::vector<unsigned char> Serialize(const framegraph_wire_Reply& r) { return Serialize(&r, framegraph_wire_Reply_desc); }

/// What Cyclone's deserialiser makes of `bytes` (checked first, as on receipt); free with
/// dds_sample_free(..., DDS_FREE_CONTENTS).
template <class Sample>
Sample Deserialize(const std::vector<unsigned char>& bytes, const dds_topic_descriptor_t& desc) {
  std::vector<unsigned char> copy(bytes.begin() + 4, bytes.end());
  std::uint32_t offset = 0;
  EXPECT_NE(dds_stream_normalize_data(reinterpret_cast<char*>(copy.data()), &offset,
                                      static_cast<std::uint32_t>(copy.size()), false, 1, desc.m_ops),
            nullptr);
  Sample out{};
  dds_istream_t is;
  dds_istream_init(&is, static_cast<std::uint32_t>(copy.size()), copy.data(), 1);
  dds_stream_read(&is, reinterpret_cast<char*>(&out), desc.m_ops);
  dds_istream_fini(&is);
  return out;
}

/// Random requests of lookups and can_transforms, with names that are empty, long, spaced or
/// non-ASCII, and times anywhere in their range.
class Requests {
 public:
  explicit Requests(unsigned seed) : rng_(seed) {}

  framegraph_wire_Request Make(std::uint32_t n_ops) {
    strings_.clear();
    strings_.reserve(4 * n_ops);
    ops_.assign(n_ops, framegraph_wire_Op{});
    travel_.assign(n_ops, framegraph_wire_TimeTravelArgs{});
    for (std::uint32_t i = 0; i < n_ops; ++i) {
      framegraph_wire_Op& op = ops_[i];
      op._d = Pick(2) == 0 ? 2u : 3u;
      framegraph_wire_QueryArgs& q = op._d == 2 ? op._u.lookup : op._u.can_transform;
      q.target = Name();
      q.source = Name();
      q.time = Time();
      if (Pick(3) == 0) {
        travel_[i].source_time = Time();
        travel_[i].fixed_frame = Name();
        q.time_travel = {1, 1, &travel_[i], false};
      }
    }
    framegraph_wire_Request r{};
    r.header = {rng_(), rng_(), rng_()};
    r.ops = {n_ops, n_ops, ops_.data(), false};
    return r;
  }

 private:
  std::uint32_t Pick(std::uint32_t n) { return static_cast<std::uint32_t>(rng_() % n); }
  char* Name() {
    static const char* const kNames[] = {"", "world", "base_link", "a b", "\xe5\x9c\xb0\xe5\x9b\xbe", "x"};
    std::string s = kNames[Pick(6)];
    if (Pick(5) == 0) s = std::string(1 + Pick(300), static_cast<char>('a' + Pick(26)));
    return strings_.emplace_back(std::move(s)).data();
  }
  framegraph_wire_TimeValue Time() {
    return {static_cast<std::int32_t>(rng_()), static_cast<std::uint32_t>(rng_())};
  }
  std::mt19937_64 rng_;
  std::vector<std::string> strings_;
  std::vector<framegraph_wire_Op> ops_;
  std::vector<framegraph_wire_TimeTravelArgs> travel_;
};

void ExpectSameQuery(const framegraph_wire_QueryArgs& a, const framegraph_wire_QueryArgs& b) {
  EXPECT_STREQ(a.target, b.target);
  EXPECT_STREQ(a.source, b.source);
  EXPECT_EQ(a.time.sec, b.time.sec);
  EXPECT_EQ(a.time.nanosec, b.time.nanosec);
  ASSERT_EQ(a.time_travel._length, b.time_travel._length);
  if (a.time_travel._length == 1) {
    EXPECT_EQ(a.time_travel._buffer[0].source_time.sec, b.time_travel._buffer[0].source_time.sec);
    EXPECT_EQ(a.time_travel._buffer[0].source_time.nanosec, b.time_travel._buffer[0].source_time.nanosec);
    EXPECT_STREQ(a.time_travel._buffer[0].fixed_frame, b.time_travel._buffer[0].fixed_frame);
  }
}

TEST(RequestViewTest, ReadsWhatCyclonesDeserialiserReads) {
  Requests make(20261218);
  for (int round = 0; round < 2000; ++round) {
    const framegraph_wire_Request sent = make.Make(static_cast<std::uint32_t>(round) % (RequestView::kMaxOps + 1));
    const std::vector<unsigned char> bytes = Serialize(sent);

    // Cyclone's way, as the server did it before: check the bytes, then deserialise.
    framegraph_wire_Request cyclone = Deserialize<framegraph_wire_Request>(bytes, framegraph_wire_Request_desc);
    RequestView view;
    ASSERT_TRUE(view.Read(bytes.data(), bytes.size())) << "round " << round;
    const framegraph_wire_Request& read = view.request();
    EXPECT_EQ(read.header.client_hi, cyclone.header.client_hi);
    EXPECT_EQ(read.header.client_lo, cyclone.header.client_lo);
    EXPECT_EQ(read.header.seq, cyclone.header.seq);
    ASSERT_EQ(read.ops._length, cyclone.ops._length);
    for (std::uint32_t i = 0; i < read.ops._length; ++i) {
      ASSERT_EQ(read.ops._buffer[i]._d, cyclone.ops._buffer[i]._d);
      if (read.ops._buffer[i]._d == 2) {
        ExpectSameQuery(read.ops._buffer[i]._u.lookup, cyclone.ops._buffer[i]._u.lookup);
      } else {
        ExpectSameQuery(read.ops._buffer[i]._u.can_transform, cyclone.ops._buffer[i]._u.can_transform);
      }
    }
    dds_sample_free(&cyclone, &framegraph_wire_Request_desc, DDS_FREE_CONTENTS);
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(RequestViewTest, LeavesEverythingElseToCyclone) {
  Requests make(7);
  {
    // More ops than it reads.
    const framegraph_wire_Request r = make.Make(RequestView::kMaxOps + 1);
    const std::vector<unsigned char> bytes = Serialize(r);
    RequestView view;
    EXPECT_FALSE(view.Read(bytes.data(), bytes.size()));
  }
  {
    // Any other op kind, anywhere in the request.
    framegraph_wire_Request r = make.Make(3);
    r.ops._buffer[1]._d = 7;  // convert
    std::memset(&r.ops._buffer[1]._u.convert, 0, sizeof(r.ops._buffer[1]._u.convert));
    char empty[] = "";
    r.ops._buffer[1]._u.convert.euler_sequence = empty;
    const std::vector<unsigned char> bytes = Serialize(r);
    RequestView view;
    EXPECT_FALSE(view.Read(bytes.data(), bytes.size()));
  }
  const framegraph_wire_Request r = make.Make(2);
  const std::vector<unsigned char> bytes = Serialize(r);
  {
    // Another encapsulation (big-endian CDR, XCDR2), or none at all.
    for (const unsigned char id : std::array<unsigned char, 3>{0x00, 0x07, 0x09}) {
      std::vector<unsigned char> other = bytes;
      other[1] = id;
      RequestView view;
      EXPECT_FALSE(view.Read(other.data(), other.size())) << "identifier " << int{id};
    }
    RequestView view;
    EXPECT_FALSE(view.Read(bytes.data(), 3));
  }
  // Every truncation: refused, never read past the end (ASan builds check that too).
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    std::vector<unsigned char> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size));
    RequestView view;
    const bool read = view.Read(cut.data(), cut.size());
    // Only a cut inside the trailing alignment padding may still read (there is none here).
    EXPECT_FALSE(read) << "read " << size << " of " << bytes.size() << " bytes";
  }
  {
    // A string without its terminating NUL.
    // The first string's length is at data offset 32 (header 24, ops count, discriminator).
    ASSERT_GT(bytes.size(), 40u);
    std::uint32_t len = 0;
    std::memcpy(&len, &bytes.at(4 + 32), 4);
    ASSERT_GT(len, 0u);
    std::vector<unsigned char> bad = bytes;
    bad.at(4 + 36 + len - 1) = 'z';
    RequestView view;
    EXPECT_FALSE(view.Read(bad.data(), bad.size()));
  }
}

/// Random replies of the results ReplyView reads.
class Replies {
 public:
  explicit Replies(unsigned seed) : rng_(seed) {}

  framegraph_wire_Reply Make(std::uint32_t n) {
    strings_.clear();
    strings_.reserve(2 * n);
    results_.assign(n, framegraph_wire_ResultBody{});
    reasons_.assign(n, framegraph_wire_ErrorInfo{});
    static const std::uint32_t kKinds[] = {0, 1, 2, 3, 10, 11};
    for (std::uint32_t i = 0; i < n; ++i) {
      framegraph_wire_ResultBody& r = results_[i];
      r._d = kKinds[rng_() % 6];
      if (r._d == 0) r._u.error = Error();
      if (r._d == 2) {
        r._u.lookup.stamp = {static_cast<std::int32_t>(rng_()), static_cast<std::uint32_t>(rng_())};
        r._u.lookup.transform = {{Num(), Num(), Num()}, {Num(), Num(), Num(), Num()}};
      }
      if (r._d == 3) {
        if (rng_() % 2 == 0) {
          reasons_[i] = Error();
          r._u.can_transform.reason = {1, 1, &reasons_[i], false};
        } else {
          r._u.can_transform.reason = {0, 0, nullptr, false};
        }
      }
    }
    framegraph_wire_Reply reply{};
    reply.client_hi = rng_();
    reply.client_lo = rng_();
    reply.seq = rng_();
    reply.results = {n, n, results_.data(), false};
    return reply;
  }

 private:
  double Num() { return std::uniform_real_distribution<double>(-1e6, 1e6)(rng_); }
  framegraph_wire_ErrorInfo Error() {
    std::string m = rng_() % 3 == 0 ? "" : std::string(1 + rng_() % 200, static_cast<char>('a' + rng_() % 26));
    return {static_cast<std::uint32_t>(rng_() % 12), strings_.emplace_back(std::move(m)).data(),
            static_cast<std::uint32_t>(rng_() % 3)};
  }
  std::mt19937_64 rng_;
  std::vector<std::string> strings_;
  std::vector<framegraph_wire_ResultBody> results_;
  std::vector<framegraph_wire_ErrorInfo> reasons_;
};

void ExpectSameError(const framegraph_wire_ErrorInfo& a, const framegraph_wire_ErrorInfo& b) {
  EXPECT_EQ(a.code, b.code);
  EXPECT_STREQ(a.message, b.message);
  EXPECT_EQ(a.extrapolation, b.extrapolation);
}

TEST(ReplyViewTest, ReadsWhatCyclonesDeserialiserReads) {
  Replies make(1812);
  for (int round = 0; round < 2000; ++round) {
    const framegraph_wire_Reply sent = make.Make(static_cast<std::uint32_t>(round) % (ReplyView::kMaxResults + 1));
    const std::vector<unsigned char> bytes = Serialize(sent);
    framegraph_wire_Reply cyclone = Deserialize<framegraph_wire_Reply>(bytes, framegraph_wire_Reply_desc);
    ReplyView view;
    ASSERT_TRUE(view.Read(bytes.data(), bytes.size())) << "round " << round;
    const framegraph_wire_Reply& read = view.reply();
    EXPECT_EQ(read.client_hi, cyclone.client_hi);
    EXPECT_EQ(read.client_lo, cyclone.client_lo);
    EXPECT_EQ(read.seq, cyclone.seq);
    ASSERT_EQ(read.results._length, cyclone.results._length);
    for (std::uint32_t i = 0; i < read.results._length; ++i) {
      const framegraph_wire_ResultBody& a = read.results._buffer[i];
      const framegraph_wire_ResultBody& b = cyclone.results._buffer[i];
      ASSERT_EQ(a._d, b._d);
      if (a._d == 0) ExpectSameError(a._u.error, b._u.error);
      if (a._d == 2) {
        EXPECT_EQ(a._u.lookup.stamp.sec, b._u.lookup.stamp.sec);
        EXPECT_EQ(a._u.lookup.stamp.nanosec, b._u.lookup.stamp.nanosec);
        EXPECT_EQ(std::memcmp(&a._u.lookup.transform, &b._u.lookup.transform, sizeof(a._u.lookup.transform)), 0);
      }
      if (a._d == 3) {
        ASSERT_EQ(a._u.can_transform.reason._length, b._u.can_transform.reason._length);
        if (a._u.can_transform.reason._length == 1) {
          ExpectSameError(a._u.can_transform.reason._buffer[0], b._u.can_transform.reason._buffer[0]);
        }
      }
    }
    dds_sample_free(&cyclone, &framegraph_wire_Reply_desc, DDS_FREE_CONTENTS);
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(ReplyViewTest, LeavesEverythingElseToCyclone) {
  Replies make(3);
  {
    const framegraph_wire_Reply r = make.Make(ReplyView::kMaxResults + 1);
    const std::vector<unsigned char> bytes = Serialize(r);
    ReplyView view;
    EXPECT_FALSE(view.Read(bytes.data(), bytes.size()));
  }
  {
    framegraph_wire_Reply r = make.Make(2);
    r.results._buffer[1]._d = 14;  // angle
    r.results._buffer[1]._u.angle.angle_rad = 1;
    const std::vector<unsigned char> bytes = Serialize(r);
    ReplyView view;
    EXPECT_FALSE(view.Read(bytes.data(), bytes.size()));
  }
  // A lookup's reply: every truncation refused.
  framegraph_wire_Reply r = make.Make(1);
  r.results._buffer[0]._d = 2;
  r.results._buffer[0]._u.lookup = {{1, 2}, {{1, 2, 3}, {1, 0, 0, 0}}};
  const std::vector<unsigned char> bytes = Serialize(r);
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    std::vector<unsigned char> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size));
    ReplyView view;
    EXPECT_FALSE(view.Read(cut.data(), cut.size())) << "read " << size << " of " << bytes.size() << " bytes";
  }
  ReplyView view;
  ASSERT_TRUE(view.Read(bytes.data(), bytes.size()));
  EXPECT_EQ(view.reply().results._buffer[0]._u.lookup.transform.translation.z, 3.0);
}

}  // namespace
}  // namespace framegraph::transport
