// RequestView (transport/src/request_view.h) against Cyclone's own CDR code: requests serialized by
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
#include "request_view.h"

namespace framegraph::transport {
namespace {

/// Cyclone's XCDR1 little-endian serialization of `request`, with its encapsulation header.
std::vector<unsigned char> Serialize(const framegraph_wire_Request& request) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 1);  // XCDR1
  dds_stream_write(&os, reinterpret_cast<const char*>(&request), framegraph_wire_Request_desc.m_ops);
  std::vector<unsigned char> out(4 + std::size_t{os.m_index}, 0);
  out[1] = 0x01;  // CDR_LE: 0x00 0x01, then two option bytes
  std::memcpy(out.data() + 4, os.m_buffer, os.m_index);
  dds_ostream_fini(&os);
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
    std::vector<unsigned char> copy(bytes.begin() + 4, bytes.end());
    std::uint32_t offset = 0;
    ASSERT_NE(dds_stream_normalize_data(reinterpret_cast<char*>(copy.data()), &offset,
                                        static_cast<std::uint32_t>(copy.size()), false, 1,
                                        framegraph_wire_Request_desc.m_ops),
              nullptr);
    framegraph_wire_Request cyclone{};
    dds_istream_t is;
    dds_istream_init(&is, static_cast<std::uint32_t>(copy.size()), copy.data(), 1);
    dds_stream_read(&is, reinterpret_cast<char*>(&cyclone), framegraph_wire_Request_desc.m_ops);
    dds_istream_fini(&is);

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

}  // namespace
}  // namespace framegraph::transport
