#include <cstring>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/recording/mcap_reader.h"
#include "framegraph/recording/mcap_writer.h"
#include "recording_fixtures.h"

namespace framegraph::recording {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::AddTfChannels;
using testing::BuildFile;
using testing::kSecond;
using testing::TfPayload;

struct Written {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  std::vector<std::uint8_t> data;
};

struct Read {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  std::vector<std::uint8_t> data;
  std::uint64_t offset;
  friend bool operator==(const Read&, const Read&) = default;
};

std::vector<Read> ReadAllMessages(const McapReader& reader) {
  std::vector<Read> out;
  McapReader::Visitor v;
  v.on_message = [&](const mcap::MessageView& m) {
    out.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time, {m.data.begin(), m.data.end()}, m.offset});
    return core::Status(core::Ok{});
  };
  const core::Status s = reader.ReadAll(v);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return out;
}

std::vector<Read> ReadIndexedMessages(const McapReader& reader, const McapReader::IndexedQuery& q) {
  std::vector<Read> out;
  const core::Status s = reader.ReadIndexed(q, [&](const mcap::MessageView& m) {
    out.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time, {m.data.begin(), m.data.end()}, m.offset});
    return core::Status(core::Ok{});
  });
  EXPECT_TRUE(s.ok()) << s.error().message;
  return out;
}

// A recording small chunks split: a static on /tf_static (latched), 40 dynamics on /tf,
// framegraph/tf now and then, and a channel of some other type.
struct Sample {
  std::vector<std::uint8_t> bytes;
  std::vector<Written> written;
  testing::TfChannels channels;
  std::uint16_t other = 0;
  std::uint64_t message_records = 0;  // before Close: no repeats are added after the last message
};

Sample MakeSample() {
  Sample s;
  McapWriterOptions options;
  options.chunk_size = 600;
  options.library = "framegraph test";
  s.bytes = BuildFile(
      [&](McapWriter& w) {
        s.channels = AddTfChannels(w);
        s.other = w.AddChannel(0, "/chatter", "json", {});
        const std::vector<std::uint8_t> st = TfPayload("base_link", "laser", 0, 0.2);
        EXPECT_TRUE(w.WriteLatched(s.channels.tf_static, 77, 1, 1 * kSecond, 1 * kSecond - 5, st).ok());
        s.written.push_back({s.channels.tf_static, 1, 1 * kSecond, 1 * kSecond - 5, st});
        for (std::uint32_t i = 0; i < 40; ++i) {
          const std::uint64_t t = 2 * kSecond + i * (kSecond / 2);
          const std::vector<std::uint8_t> d = TfPayload("odom", "base_link", static_cast<std::int32_t>(t / kSecond), i,
                                                        static_cast<std::uint32_t>(t % kSecond));
          EXPECT_TRUE(w.Write(s.channels.tf, i + 1, t, t - 1000, d).ok());
          s.written.push_back({s.channels.tf, i + 1, t, t - 1000, d});
          if (i % 10 == 0) {
            const std::vector<std::uint8_t> j = {'{', '}'};
            EXPECT_TRUE(w.Write(s.other, i, t + 1, t + 1, j).ok());
            s.written.push_back({s.other, i, t + 1, t + 1, j});
          }
        }
        s.message_records = w.message_count();
      },
      options);
  return s;
}

TEST(McapTest, WriteReadRoundTrip) {
  const Sample s = MakeSample();
  core::Result<McapReader> reader = McapReader::Open(s.bytes);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader->header().profile, "ros2");
  EXPECT_EQ(reader->header().library, "framegraph test");

  const McapSummary& summary = reader->summary();
  ASSERT_TRUE(summary.present);
  ASSERT_EQ(summary.schemas.size(), 2u);
  EXPECT_EQ(summary.schemas.at(1).name, "tf2_msgs/msg/TFMessage");
  EXPECT_EQ(summary.schemas.at(1).encoding, "ros2msg");
  EXPECT_EQ(summary.schemas.at(1).data, TfMessageDefinition());
  EXPECT_EQ(summary.schemas.at(2).data, FramegraphIdl());
  ASSERT_EQ(summary.channels.size(), 5u);
  EXPECT_EQ(summary.channels.at(s.channels.tf_static).topic, "/tf_static");
  EXPECT_THAT(summary.channels.at(s.channels.tf_static).metadata.at("offered_qos_profiles"), HasSubstr("durability: 1"));
  ASSERT_TRUE(summary.statistics.has_value());
  const mcap::Statistics& stats = *summary.statistics;
  EXPECT_EQ(stats.message_count, s.message_records);
  EXPECT_EQ(stats.schema_count, 2);
  EXPECT_EQ(stats.channel_count, 5u);
  EXPECT_EQ(stats.metadata_count, 1u);
  const std::size_t chunks = summary.chunk_indexes.size();
  EXPECT_EQ(stats.chunk_count, chunks);
  EXPECT_GT(chunks, 3u) << "the test wants several chunks";
  EXPECT_EQ(stats.message_start_time, 1 * kSecond);
  EXPECT_EQ(stats.message_end_time, 2 * kSecond + 39 * (kSecond / 2));
  EXPECT_EQ(stats.channel_message_counts.at(s.channels.tf), 40u);
  EXPECT_EQ(stats.channel_message_counts.at(s.channels.tf_static), chunks) << "once, then once per later chunk";
  ASSERT_EQ(summary.metadata_indexes.size(), 1u);
  core::Result<mcap::Metadata> meta = reader->ReadMetadata(summary.metadata_indexes[0]);
  ASSERT_TRUE(meta.ok()) << meta.error().message;
  EXPECT_EQ(meta->name, "framegraph");

  // Everything written comes back in order; the static comes back once as written and then at
  // the start of every later chunk, with its own sequence and publish time.
  const std::vector<Read> all = ReadAllMessages(*reader);
  EXPECT_EQ(all.size(), s.message_records);
  std::vector<Read> originals;
  std::size_t repeats = 0;
  for (const Read& r : all) {
    if (r.channel == s.channels.tf_static && repeats++ > 0) {
      EXPECT_EQ(r.sequence, 1u);
      EXPECT_EQ(r.publish_time, 1 * kSecond - 5);
      EXPECT_EQ(r.data, s.written[0].data);
      continue;
    }
    originals.push_back(r);
  }
  ASSERT_EQ(originals.size(), s.written.size());
  for (std::size_t i = 0; i < originals.size(); ++i) {
    EXPECT_EQ(originals[i].channel, s.written[i].channel) << i;
    EXPECT_EQ(originals[i].sequence, s.written[i].sequence) << i;
    EXPECT_EQ(originals[i].log_time, s.written[i].log_time) << i;
    EXPECT_EQ(originals[i].publish_time, s.written[i].publish_time) << i;
    EXPECT_EQ(originals[i].data, s.written[i].data) << i;
  }
  // Each chunk (but the first) starts with the static repeat, stamped with the chunk's start.
  for (std::size_t c = 1; c < summary.chunk_indexes.size(); ++c) {
    const mcap::ChunkIndex& ci = summary.chunk_indexes[c];
    McapReader::IndexedQuery q;
    q.channels = {s.channels.tf_static};
    q.start_time = ci.message_start_time;
    q.end_time = ci.message_end_time;
    const std::vector<Read> in_chunk = ReadIndexedMessages(*reader, q);
    ASSERT_FALSE(in_chunk.empty()) << "chunk " << c << " has no static";
    EXPECT_EQ(in_chunk.back().log_time, ci.message_start_time);
  }
}

TEST(McapTest, IndexedReadsAgreeWithTheLinearRead) {
  const Sample s = MakeSample();
  core::Result<McapReader> reader = McapReader::Open(s.bytes);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  const std::vector<Read> all = ReadAllMessages(*reader);
  EXPECT_EQ(ReadIndexedMessages(*reader, {}), all);

  McapReader::IndexedQuery q;
  q.channels = {s.channels.tf};
  q.start_time = 5 * kSecond;
  q.end_time = 10 * kSecond;
  std::vector<Read> expected;
  for (const Read& r : all) {
    if (r.channel == s.channels.tf && r.log_time >= q.start_time && r.log_time <= q.end_time) expected.push_back(r);
  }
  ASSERT_EQ(expected.size(), 11u);
  EXPECT_EQ(ReadIndexedMessages(*reader, q), expected);
}

TEST(McapTest, EmptyRecordingIsValid) {
  const std::vector<std::uint8_t> bytes = BuildFile([](McapWriter&) {});
  core::Result<McapReader> reader = McapReader::Open(bytes);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_TRUE(ReadAllMessages(*reader).empty());
  EXPECT_TRUE(ReadIndexedMessages(*reader, {}).empty());
  EXPECT_EQ(reader->summary().statistics->message_count, 0u);
}

TEST(McapTest, LatchedMessagesAreBoundedAndEachKeyKeepsItsLatest) {
  McapWriterOptions options;
  options.chunk_size = 1;  // every message closes its chunk
  options.max_latched_messages = 2;
  std::uint64_t dropped = 0;
  const std::vector<std::uint8_t> bytes = BuildFile(
      [&](McapWriter& w) {
        const std::uint16_t c = w.AddChannel(0, "/tf_static", "cdr", {});
        const std::vector<std::uint8_t> a = {1}, b = {2}, a2 = {3}, x = {4};
        ASSERT_TRUE(w.WriteLatched(c, 1, 1, 10, 10, a).ok());
        ASSERT_TRUE(w.WriteLatched(c, 2, 2, 20, 20, b).ok());
        ASSERT_TRUE(w.WriteLatched(c, 3, 3, 30, 30, x).ok());  // a third key: not remembered
        ASSERT_TRUE(w.WriteLatched(c, 1, 4, 40, 40, a2).ok());  // replaces key 1
        ASSERT_TRUE(w.Write(c, 5, 50, 50, x).ok());
        dropped = w.latched_dropped();
      },
      options);
  EXPECT_EQ(dropped, 1u);
  core::Result<McapReader> reader = McapReader::Open(bytes);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  std::vector<std::pair<std::uint32_t, std::uint64_t>> seen;  // (sequence, log time)
  for (const Read& r : ReadAllMessages(*reader)) seen.emplace_back(r.sequence, r.log_time);
  const std::vector<std::pair<std::uint32_t, std::uint64_t>> expected = {
      {1, 10},                    // chunk 1
      {1, 20}, {2, 20},           // chunk 2: repeat of key 1, then b
      {1, 30}, {2, 30}, {3, 30},  // chunk 3: repeats, then x
      {2, 40}, {4, 40},           // chunk 4: key 1 is being replaced, so only b repeats
      {4, 50}, {2, 50}, {5, 50},  // chunk 5: both remembered keys (map order: key 1, key 2)
  };
  EXPECT_EQ(seen, expected);
}

// ---- bad files ------------------------------------------------------------------------------

std::string OpenError(const std::vector<std::uint8_t>& bytes) {
  core::Result<McapReader> reader = McapReader::Open(bytes);
  if (reader.ok()) return "(opened)";
  EXPECT_EQ(reader.error().code, core::ErrorCode::kParse);
  return reader.error().message;
}

std::string ReadError(const std::vector<std::uint8_t>& bytes) {
  core::Result<McapReader> reader = McapReader::Open(bytes);
  if (!reader.ok()) return "(did not open) " + reader.error().message;
  const core::Status s = reader->ReadAll({});
  return s.ok() ? "(read)" : s.error().message;
}

std::string IndexedError(const std::vector<std::uint8_t>& bytes) {
  core::Result<McapReader> reader = McapReader::Open(bytes);
  if (!reader.ok()) return "(did not open) " + reader.error().message;
  const core::Status s = reader->ReadIndexed({}, [](const mcap::MessageView&) { return core::Status(core::Ok{}); });
  return s.ok() ? "(read)" : s.error().message;
}

TEST(McapBadFileTest, EveryTruncationIsAnErrorNamingTheOffset) {
  const Sample s = MakeSample();
  for (std::size_t n = 0; n < s.bytes.size(); ++n) {
    const std::vector<std::uint8_t> cut(s.bytes.begin(), s.bytes.begin() + static_cast<std::ptrdiff_t>(n));
    const std::string error = OpenError(cut);
    ASSERT_NE(error, "(opened)") << "a file cut to " << n << " bytes opened";
    if (n >= 8 + 9 + 8 + 37 + 29 + 8) {  // past the header, room for a footer
      ASSERT_EQ(error, "truncated: no MCAP magic at the end of the file (offset " + std::to_string(n - 8) +
                           "; the file is " + std::to_string(n) + " bytes): it was cut short, or the recording was not closed");
    }
  }
  EXPECT_EQ(OpenError({}), "truncated: the file is 0 bytes, shorter than the 8-byte MCAP magic at offset 0");
  const std::vector<std::uint8_t> prefix_cut(s.bytes.begin(), s.bytes.begin() + 12);
  EXPECT_EQ(OpenError(prefix_cut),
            "truncated: the file ends at offset 12 inside the record prefix that starts at offset 8 (4 of 9 bytes)");
  const std::vector<std::uint8_t> header_cut(s.bytes.begin(), s.bytes.begin() + 20);
  EXPECT_EQ(OpenError(header_cut),
            "truncated: Header record at offset 8 declares 27 bytes of content but the file has only 3 left");
}

TEST(McapBadFileTest, WrongMagic) {
  Sample s = MakeSample();
  std::vector<std::uint8_t> b = s.bytes;
  b[1] = 'X';
  EXPECT_EQ(OpenError(b), "not an MCAP file: bad magic at offset 0 (expected 89 4d 43 41 50 30 0d 0a)");
  b = s.bytes;
  b[5] = '1';
  EXPECT_EQ(OpenError(b), "unsupported MCAP major version byte 0x31 at offset 5 (this reader knows version '0')");
  const std::string text = "just some text that is long enough to be a file";
  EXPECT_THAT(OpenError(std::vector<std::uint8_t>(text.begin(), text.end())), HasSubstr("bad magic at offset 0"));
}

TEST(McapBadFileTest, CrcMismatchesNameWhereTheyAre) {
  const Sample s = MakeSample();
  core::Result<McapReader> reader = McapReader::Open(s.bytes);
  ASSERT_TRUE(reader.ok());
  const mcap::ChunkIndex second = reader->summary().chunk_indexes.at(1);

  // A byte of a message inside the second chunk: that chunk's CRC.
  std::vector<std::uint8_t> b = s.bytes;
  b[second.chunk_start_offset + second.chunk_length - 3] ^= 0x40;
  EXPECT_THAT(ReadError(b), StartsWith("CRC mismatch in the Chunk record at offset " +
                                       std::to_string(second.chunk_start_offset) + ": its records (offset " +
                                       std::to_string(second.chunk_start_offset + 9 + 40) + ", "));
  EXPECT_THAT(IndexedError(b), StartsWith("CRC mismatch in the Chunk record at offset " +
                                          std::to_string(second.chunk_start_offset)));

  // A byte of a message index (outside chunks): only the data section CRC sees it.
  const std::uint64_t index_at = second.chunk_start_offset + second.chunk_length;
  b = s.bytes;
  b[index_at + 9 + 2 + 4 + 3] ^= 0x01;  // inside the first entry's log time
  std::uint64_t data_end = 0;
  {
    core::Result<McapReader> r = McapReader::Open(s.bytes);
    data_end = r->footer().summary_start - 13;
  }
  EXPECT_THAT(ReadError(b), StartsWith("data section CRC mismatch: bytes 0 to " + std::to_string(data_end) + " hash to "));
  // ...and the indexed reader notices the index no longer matches its message.
  EXPECT_THAT(IndexedError(b), HasSubstr("does not match its message index entry"));

  // A byte of the summary: the footer's summary CRC.
  b = s.bytes;
  const std::uint64_t summary_start = reader->footer().summary_start;
  b[summary_start + 20] ^= 0x01;
  EXPECT_THAT(OpenError(b), StartsWith("summary CRC mismatch: the summary from offset " + std::to_string(summary_start) +
                                       " to the Footer at offset " + std::to_string(s.bytes.size() - 8 - 29)));
}

TEST(McapBadFileTest, LengthsThatRunPastTheirRecordAreTruncationErrors) {
  const Sample s = MakeSample();
  core::Result<McapReader> reader = McapReader::Open(s.bytes);
  ASSERT_TRUE(reader.ok());
  const std::uint64_t chunk = reader->summary().chunk_indexes.at(0).chunk_start_offset;
  std::vector<std::uint8_t> b = s.bytes;
  b[chunk + 8] = 0x7F;  // the chunk's content length, top byte
  EXPECT_THAT(ReadError(b), StartsWith("truncated: Chunk record at offset " + std::to_string(chunk) + " declares "));
}

// ---- hand-assembled files, for what the writer never produces --------------------------------

class Assembler {
 public:
  Assembler() { bytes_.assign(mcap::kMagic.begin(), mcap::kMagic.end()); }
  Assembler& U8(std::uint8_t v) { return Le(v, 1); }
  Assembler& U16(std::uint16_t v) { return Le(v, 2); }
  Assembler& U32(std::uint32_t v) { return Le(v, 4); }
  Assembler& U64(std::uint64_t v) { return Le(v, 8); }
  Assembler& Str(const std::string& s) {
    U32(static_cast<std::uint32_t>(s.size()));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    return *this;
  }
  /// A whole record: opcode, length, content.
  Assembler& Record(std::uint8_t op, const std::vector<std::uint8_t>& content) {
    U8(op).U64(content.size());
    bytes_.insert(bytes_.end(), content.begin(), content.end());
    return *this;
  }
  std::size_t size() const { return bytes_.size(); }
  /// Data End (CRC 0), a Footer without summary, magic.
  std::vector<std::uint8_t> Finish() {
    Record(0x0F, {0, 0, 0, 0});
    U8(0x02).U64(20).U64(0).U64(0).U32(0);
    bytes_.insert(bytes_.end(), mcap::kMagic.begin(), mcap::kMagic.end());
    return bytes_;
  }
  std::vector<std::uint8_t> bytes_;

 private:
  Assembler& Le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
};

std::vector<std::uint8_t> Content(const std::function<void(Assembler&)>& fill) {
  Assembler a;
  fill(a);
  return {a.bytes_.begin() + 8, a.bytes_.end()};
}

Assembler WithHeader() {
  Assembler a;
  a.Record(0x01, Content([](Assembler& c) { c.Str("ros2").Str("hand"); }));
  return a;
}

TEST(McapHandBuiltTest, MinimalFileWithoutSummary) {
  const std::vector<std::uint8_t> b = WithHeader().Finish();
  core::Result<McapReader> reader = McapReader::Open(b);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_FALSE(reader->summary().present);
  EXPECT_EQ(ReadError(b), "(read)");
  EXPECT_THAT(IndexedError(b), HasSubstr("no summary section"));
}

TEST(McapHandBuiltTest, StructuralErrorsNameTheirOffsets) {
  {  // a message on a channel never defined
    Assembler a = WithHeader();
    const std::size_t at = a.size();
    a.Record(0x05, Content([](Assembler& c) { c.U16(3).U32(0).U64(1).U64(1); }));
    EXPECT_EQ(ReadError(a.Finish()), "Message record at offset " + std::to_string(at) +
                                         " is on channel id 3, which no Channel record before it defines");
  }
  {  // a channel naming a schema never defined
    Assembler a = WithHeader();
    const std::size_t at = a.size();
    a.Record(0x04, Content([](Assembler& c) { c.U16(1).U16(9).Str("/tf").Str("cdr").U32(0); }));
    EXPECT_EQ(ReadError(a.Finish()), "Channel record at offset " + std::to_string(at) +
                                         " (/tf) refers to schema id 9, which no Schema record before it defines");
  }
  {  // schema id 0
    Assembler a = WithHeader();
    const std::size_t at = a.size();
    a.Record(0x03, Content([](Assembler& c) { c.U16(0).Str("x").Str("y").Str(""); }));
    EXPECT_THAT(ReadError(a.Finish()), HasSubstr("Schema record at offset " + std::to_string(at) + ": schema id 0"));
  }
  {  // a compressed chunk
    Assembler a = WithHeader();
    const std::size_t at = a.size();
    a.Record(0x06, Content([](Assembler& c) { c.U64(0).U64(0).U64(0).U32(0).Str("zstd").U64(0); }));
    EXPECT_EQ(ReadError(a.Finish()), "Chunk record at offset " + std::to_string(at) +
                                         " is compressed with 'zstd', which this reader does not support (framegraph "
                                         "writes uncompressed chunks)");
  }
  {  // a Footer inside the data section
    Assembler a = WithHeader();
    const std::size_t at = a.size();
    a.Record(0x02, Content([](Assembler& c) { c.U64(0).U64(0).U32(0); }));
    EXPECT_EQ(ReadError(a.Finish()), "Footer record at offset " + std::to_string(at) + " is not allowed in the data section");
  }
  {  // a field running past its record: the string length inside a Channel
    Assembler a = WithHeader();
    const std::size_t at = a.size();
    a.Record(0x04, Content([](Assembler& c) { c.U16(1).U16(0).U32(1000); }));
    EXPECT_EQ(ReadError(a.Finish()), "Channel record at offset " + std::to_string(at) + ": field topic at offset " +
                                         std::to_string(at + 9 + 8) + " needs 1000 bytes but only 0 are left");
  }
  {  // records of unknown (future or application) opcodes are skipped, as the spec asks
    Assembler a = WithHeader();
    a.Record(0x80, {1, 2, 3}).Record(0x42, {});
    EXPECT_EQ(ReadError(a.Finish()), "(read)");
  }
  {  // no Data End
    Assembler a = WithHeader();
    const std::size_t end = a.size();
    a.U8(0x02).U64(20).U64(0).U64(0).U32(0);
    a.bytes_.insert(a.bytes_.end(), mcap::kMagic.begin(), mcap::kMagic.end());
    EXPECT_EQ(ReadError(a.bytes_), "truncated: the data section ends at offset " + std::to_string(end) +
                                       " without a Data End record");
  }
}

}  // namespace
}  // namespace framegraph::recording
