// The request reader's raw sample type (transport/src/raw_sample_type.h): bytes kept as they
// arrived, checked later exactly as Cyclone's own sertype checks them on arrival.
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata.h>

#include "framegraph.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/domain.h"
#include "raw_sample_type.h"

namespace framegraph::transport {
namespace {

/// A request of `n` lookups of "base_link" in "world".
struct SomeRequest {
  explicit SomeRequest(std::uint32_t n) : ops(n) {
    for (auto& op : ops) {
      op._d = 2;  // lookup
      op._u.lookup.target = const_cast<char*>("world");
      op._u.lookup.source = const_cast<char*>("base_link");
      op._u.lookup.time = {12, 500};
    }
    sample.header = {7, 8, 9};
    sample.ops = {n, n, ops.data(), false};
  }
  std::vector<framegraph_wire_Op> ops;
  framegraph_wire_Request sample{};
};

/// `sample` as a writer sends it: the encapsulation header (XCDR1, little- or big-endian), then
/// the data.
std::vector<unsigned char> Wire(const framegraph_wire_Request& sample, bool big_endian = false) {
  std::vector<unsigned char> out(4, 0);
  out[1] = big_endian ? 0x00 : 0x01;
  if (big_endian) {
    dds_ostreamBE_t os;
    dds_ostreamBE_init(&os, 0, 1);
    EXPECT_NE(dds_stream_writeBE(&os, reinterpret_cast<const char*>(&sample), framegraph_wire_Request_desc.m_ops), nullptr);
    out.insert(out.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
    dds_ostreamBE_fini(&os);
  } else {
    dds_ostream_t os;
    dds_ostream_init(&os, 0, 1);
    EXPECT_NE(dds_stream_write(&os, reinterpret_cast<const char*>(&sample), framegraph_wire_Request_desc.m_ops), nullptr);
    out.insert(out.end(), os.m_buffer, os.m_buffer + os.m_index);
    dds_ostream_fini(&os);
  }
  return out;
}

class RawSampleTypeTest : public ::testing::Test {
 protected:
  /// The raw sample of `bytes`, released at the end of the test.
  ddsi_serdata* Raw(const std::vector<unsigned char>& bytes) {
    ddsi_serdata* d = type_.Sample(bytes.data(), bytes.size());
    if (d != nullptr) samples_.push_back(d);
    return d;
  }
  /// The bytes a reader of the raw sample sees (dds_takecdr's serdata, to_ser).
  static std::vector<unsigned char> Bytes(ddsi_serdata* d) {
    std::vector<unsigned char> out(ddsi_serdata_size(d));
    ddsi_serdata_to_ser(d, 0, out.size(), out.data());
    return out;
  }
  void TearDown() override {
    for (ddsi_serdata* d : samples_) ddsi_serdata_unref(d);
  }

  RawSampleTypeForTesting type_{framegraph_wire_Request_desc};
  std::vector<ddsi_serdata*> samples_;
};

TEST_F(RawSampleTypeTest, KeepsTheBytesAsTheyArrivedAndReadsThemOnlyOnceChecked) {
  const SomeRequest request(3);
  const std::vector<unsigned char> wire = Wire(request.sample);
  ddsi_serdata* d = Raw(wire);
  ASSERT_NE(d, nullptr);
  EXPECT_TRUE(IsRawSample(d));
  EXPECT_EQ(Bytes(d), wire);

  framegraph_wire_Request out{};
  EXPECT_FALSE(ddsi_serdata_to_sample(d, &out, nullptr, nullptr)) << "unchecked bytes must not be deserialized";
  ASSERT_TRUE(ValidateRawSample(d));
  EXPECT_TRUE(ValidateRawSample(d)) << "idempotent";
  EXPECT_EQ(Bytes(d), wire) << "a little-endian sample is left as it is";
  ASSERT_TRUE(ddsi_serdata_to_sample(d, &out, nullptr, nullptr));
  EXPECT_EQ(out.header.client_hi, 7u);
  EXPECT_EQ(out.header.client_lo, 8u);
  EXPECT_EQ(out.header.seq, 9u);
  ASSERT_EQ(out.ops._length, 3u);
  EXPECT_EQ(out.ops._buffer[2]._d, 2u);
  EXPECT_STREQ(out.ops._buffer[2]._u.lookup.target, "world");
  EXPECT_STREQ(out.ops._buffer[2]._u.lookup.source, "base_link");
  EXPECT_EQ(out.ops._buffer[2]._u.lookup.time.nanosec, 500u);
  dds_sample_free(&out, &framegraph_wire_Request_desc, DDS_FREE_CONTENTS);
}

TEST_F(RawSampleTypeTest, ABigEndianSampleIsSwappedToWhatALittleEndianWriterSends) {
  const SomeRequest request(2);
  ddsi_serdata* d = Raw(Wire(request.sample, /*big_endian=*/true));
  ASSERT_NE(d, nullptr);
  ASSERT_TRUE(ValidateRawSample(d));
  EXPECT_EQ(Bytes(d), Wire(request.sample)) << "the in-place readers (wire_view.h) read little-endian only";
}

TEST_F(RawSampleTypeTest, RefusesWhatCyclonesOwnCheckRefuses) {
  const SomeRequest request(2);
  const std::vector<unsigned char> good = Wire(request.sample);

  std::vector<unsigned char> truncated(good.begin(), good.end() - 6);
  ASSERT_NE(Raw(truncated), nullptr);
  EXPECT_FALSE(ValidateRawSample(Raw(truncated)));

  std::vector<unsigned char> unterminated = good;  // "base_link" of the last op loses its NUL
  for (std::size_t i = unterminated.size(); i-- > 0;) {
    if (unterminated[i] == 0 && i > 0 && unterminated[i - 1] == 'k') {
      unterminated[i] = 'x';
      break;
    }
  }
  EXPECT_FALSE(ValidateRawSample(Raw(unterminated)));

  std::vector<unsigned char> too_many = good;  // the ops sequence claims far more than is there
  too_many[4 + 24] = 0xff;
  EXPECT_FALSE(ValidateRawSample(Raw(too_many)));

  std::vector<unsigned char> parameter_list = good;  // PL_CDR_LE: not how a @final type travels
  parameter_list[1] = 0x03;
  EXPECT_FALSE(ValidateRawSample(Raw(parameter_list)));

  std::vector<unsigned char> padded = good;  // more padding claimed than there is data
  padded.resize(6);
  padded[3] = 0x03;
  EXPECT_FALSE(ValidateRawSample(Raw(padded)));

  const std::vector<unsigned char> header_only(good.begin(), good.begin() + 2);
  EXPECT_FALSE(ValidateRawSample(Raw(header_only)));

  framegraph_wire_Request out{};
  EXPECT_FALSE(ddsi_serdata_to_sample(Raw(truncated), &out, nullptr, nullptr));
}

TEST_F(RawSampleTypeTest, OnlyItsOwnSamplesAreRaw) {
  EXPECT_FALSE(IsRawSample(nullptr));
  EXPECT_FALSE(ValidateRawSample(nullptr));
}

// End to end, through a real topic: a writer of the generated type matches a reader of the raw
// type by name, and what it writes arrives byte for byte.
TEST(RawSampleTopicTest, AWriterOfTheGeneratedTypeReachesAReaderOfTheRawType) {
  // Two participants of this test process's own domain (loopback, as every test's).
  const auto domain = static_cast<dds_domainid_t>(testing::TestDomain());
  Participant reading(domain);
  Participant writing(domain);
  const dds_entity_t raw_topic = CreateRawSampleTopic(reading.get(), framegraph_wire_Request_desc, "raw_sample_type_test");
  ASSERT_GT(raw_topic, 0) << dds_strretcode(raw_topic);
  const dds_entity_t topic =
      dds_create_topic(writing.get(), &framegraph_wire_Request_desc, "raw_sample_type_test", nullptr, nullptr);
  ASSERT_GT(topic, 0);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  const dds_entity_t reader = dds_create_reader(reading.get(), raw_topic, qos, nullptr);
  const dds_entity_t writer = dds_create_writer(writing.get(), topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(reader, 0) << dds_strretcode(reader);
  ASSERT_GT(writer, 0);

  dds_publication_matched_status_t matched{};
  for (int i = 0; i < 500 && matched.current_count == 0; ++i) {
    ASSERT_EQ(dds_get_publication_matched_status(writer, &matched), DDS_RETCODE_OK);
    if (matched.current_count == 0) dds_sleepfor(DDS_MSECS(10));
  }
  ASSERT_EQ(matched.current_count, 1u) << "the writer never matched the raw reader";

  const SomeRequest request(4);
  ASSERT_EQ(dds_write(writer, &request.sample), DDS_RETCODE_OK);
  ddsi_serdata* taken = nullptr;
  dds_sample_info_t info;
  for (int i = 0; i < 500; ++i) {
    if (dds_takecdr(reader, &taken, 1, &info, DDS_ANY_STATE) == 1) break;
    dds_sleepfor(DDS_MSECS(10));
  }
  ASSERT_NE(taken, nullptr) << "nothing arrived";
  EXPECT_TRUE(IsRawSample(taken));
  std::vector<unsigned char> bytes(ddsi_serdata_size(taken));
  ddsi_serdata_to_ser(taken, 0, bytes.size(), bytes.data());
  EXPECT_EQ(bytes, Wire(request.sample));
  EXPECT_TRUE(ValidateRawSample(taken));
  ddsi_serdata_unref(taken);
}

}  // namespace
}  // namespace framegraph::transport
