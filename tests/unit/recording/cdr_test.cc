#include "framegraph/recording/cdr.h"

#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace framegraph::recording {
namespace {

using ::testing::HasSubstr;

RosTfMessage OneTransform() {
  RosTfMessage m;
  RosTransformStamped t;
  t.stamp = {1, 500000000};
  t.frame_id = "map";
  t.child_frame_id = "base_link";
  t.tx = 1;
  t.ty = 2;
  t.tz = 3;
  t.qx = 0;
  t.qy = 0;
  t.qz = 0;
  t.qw = 1;
  m.transforms.push_back(t);
  return m;
}

double DoubleAt(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  double v = 0;
  std::memcpy(&v, bytes.data() + at, 8);  // little-endian host (x86-64, as the machine is)
  return v;
}

// TF2_REFERENCE.md §4: this message, as idlc/Cyclone serialise it, is 100 bytes with the doubles
// at payload offset 44.
TEST(CdrTest, TfMessageLayoutIsRmwCyclonedds) {
  const std::vector<std::uint8_t> bytes = EncodeRosTfMessage(OneTransform());
  ASSERT_EQ(bytes.size(), 100u);
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01);  // CDR_LE
  EXPECT_EQ(bytes[2], 0x00);
  EXPECT_EQ(bytes[3], 0x00);  // no padding
  EXPECT_EQ(bytes[4], 1);     // one transform
  EXPECT_EQ(bytes[8], 1);     // sec
  EXPECT_EQ(bytes[16], 4);    // "map" + NUL
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&bytes[20])), "map");
  EXPECT_EQ(bytes[24], 10);  // "base_link" + NUL
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&bytes[28])), "base_link");
  EXPECT_EQ(DoubleAt(bytes, 44), 1.0);
  EXPECT_EQ(DoubleAt(bytes, 44 + 6 * 8), 1.0);  // w last (ROS order x, y, z, w)
}

TEST(CdrTest, RoundTripsInEveryEncoding) {
  RosTfMessage m = OneTransform();
  RosTransformStamped t2 = m.transforms[0];
  t2.stamp = {-2, 300000000};
  t2.frame_id = "base_link";
  t2.child_frame_id = "a_rather_long_frame_name_of_the_camera";
  t2.qx = 0.5;
  t2.qw = -0.25;
  m.transforms.push_back(t2);
  WireTransformBatch b;
  b.authority = "demo";
  b.transforms.push_back({{3, 7}, "odom", "base_link", 0.1, 0.2, 0.3, 0.9, 0.1, 0.2, 0.3});
  b.transforms.push_back({{4, 8}, "base_link", "laser", -1, -2, -3, 1, 0, 0, 0});
  for (CdrEncoding e : {CdrEncoding::kCdrLe, CdrEncoding::kCdrBe, CdrEncoding::kCdr2Le, CdrEncoding::kCdr2Be}) {
    SCOPED_TRACE(static_cast<int>(e));
    const std::vector<std::uint8_t> tf = EncodeRosTfMessage(m, e);
    EXPECT_EQ(tf[1], static_cast<std::uint8_t>(e));
    EXPECT_EQ((tf.size() - 4) % 4, 0u);
    core::Result<RosTfMessage> decoded = DecodeRosTfMessage(tf);
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    EXPECT_EQ(*decoded, m);
    core::Result<WireTransformBatch> batch = DecodeWireTransformBatch(EncodeWireTransformBatch(b, e));
    ASSERT_TRUE(batch.ok()) << batch.error().message;
    EXPECT_EQ(*batch, b);
  }
  // XCDR2 aligns doubles to 4, XCDR1 to 8: the same message is shorter.
  EXPECT_LT(EncodeRosTfMessage(m, CdrEncoding::kCdr2Le).size(), EncodeRosTfMessage(m, CdrEncoding::kCdrLe).size());
}

TEST(CdrTest, EmptyMessage) {
  const std::vector<std::uint8_t> bytes = EncodeRosTfMessage(RosTfMessage{});
  EXPECT_EQ(bytes.size(), 8u);
  core::Result<RosTfMessage> m = DecodeRosTfMessage(bytes);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->transforms.empty());
}

std::string DecodeError(std::vector<std::uint8_t> bytes) {
  core::Result<RosTfMessage> m = DecodeRosTfMessage(bytes);
  if (m.ok()) return "(decoded)";
  EXPECT_EQ(m.error().code, core::ErrorCode::kParse);
  return m.error().message;
}

void PutU32(std::vector<std::uint8_t>& bytes, std::size_t at, std::uint32_t v) { std::memcpy(&bytes[at], &v, 4); }

TEST(CdrTest, GarbageIsAnErrorNamingThePayloadOffset) {
  const std::vector<std::uint8_t> good = EncodeRosTfMessage(OneTransform());
  EXPECT_THAT(DecodeError({0, 1}), HasSubstr("shorter than its 4-byte encapsulation header at payload offset 0"));
  EXPECT_THAT(DecodeError({0, 3, 0, 0, 0, 0, 0, 0}), HasSubstr("unsupported encapsulation 0x0003 at payload offset 0"));

  std::vector<std::uint8_t> b = good;
  PutU32(b, 4, 1'000'000);  // sequence length
  EXPECT_THAT(DecodeError(b), HasSubstr("sequence transforms claims 1000000 elements, more than the 65536 allowed at "
                                        "payload offset 4"));
  b = good;
  PutU32(b, 4, 2);
  EXPECT_THAT(DecodeError(b), HasSubstr("sequence transforms claims 2 elements, but only 92 bytes are left at payload "
                                        "offset 4"));
  b = good;
  PutU32(b, 24, 0xFFFFFFFFu);  // child_frame_id length
  EXPECT_THAT(DecodeError(b), HasSubstr("string child_frame_id claims 4294967295 bytes, 72 are left at payload offset 24"));
  b = good;
  b[23] = 'x';  // "map" loses its NUL
  EXPECT_THAT(DecodeError(b), HasSubstr("string header.frame_id does not end in NUL at payload offset 16"));
  b = good;
  b[21] = 0;  // a NUL inside "map"
  EXPECT_THAT(DecodeError(b), HasSubstr("string header.frame_id holds a NUL before its end at payload offset 16"));
  b = good;
  PutU32(b, 16, 0);
  EXPECT_THAT(DecodeError(b), HasSubstr("string header.frame_id has length 0"));
  b = good;
  b.resize(96);  // cut inside the last double
  EXPECT_THAT(DecodeError(b), HasSubstr("transform.rotation.w needs 8 bytes, 4 are left at payload offset 92"));
  b = good;
  b.insert(b.end(), 8, 0);
  EXPECT_THAT(DecodeError(b), HasSubstr("8 bytes follow the end of the message at payload offset 100"));
  b = good;
  b.insert(b.end(), 3, 0);  // alignment padding is fine
  EXPECT_EQ(DecodeError(b), "(decoded)");
}

TEST(CdrTest, EveryTruncationAndEveryByteFlipIsHandled) {
  RosTfMessage m = OneTransform();
  m.transforms.push_back(m.transforms[0]);
  const std::vector<std::uint8_t> good = EncodeRosTfMessage(m);
  for (std::size_t n = 0; n < good.size(); ++n) {
    std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_FALSE(DecodeRosTfMessage(cut).ok()) << "decoded a message cut to " << n << " bytes";
  }
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (const int x : {0x01, 0x80, 0xFF}) {
      std::vector<std::uint8_t> b = good;
      b[i] = static_cast<std::uint8_t>(b[i] ^ x);
      (void)DecodeRosTfMessage(b);  // must not crash; sanitizer builds check for more
      (void)DecodeWireTransformBatch(b);
    }
  }
}

}  // namespace
}  // namespace framegraph::recording
