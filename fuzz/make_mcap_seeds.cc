// Writes small, valid MCAP recordings into a directory: the seed corpus of the mcap_reader
// fuzzer (fuzz/corpus/mcap_reader/). Small on purpose: libFuzzer mutates faster when its inputs
// are a few kilobytes, and these still reach every record type the reader knows.
//   framegraph-make-mcap-seeds fuzz/corpus/mcap_reader
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "framegraph/recording/cdr.h"
#include "framegraph/recording/mcap_writer.h"
#include "framegraph/recording/tf_channels.h"

namespace {

using namespace framegraph::recording;

constexpr std::uint64_t kSecond = 1'000'000'000;

std::vector<std::uint8_t> Tf(const char* parent, const char* child, std::int32_t sec, double x) {
  RosTfMessage m;
  m.transforms.push_back({{sec, 0}, parent, child, x, 0, 0, 0, 0, 0, 1});
  return EncodeRosTfMessage(m);
}

bool Write(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(out);
}

std::vector<std::uint8_t> Build(std::size_t chunk_size, int messages, bool with_framegraph, bool with_other) {
  std::vector<std::uint8_t> bytes;
  McapWriterOptions options;
  options.chunk_size = chunk_size;
  auto writer = McapWriter::Create(std::make_unique<MemorySink>(bytes), options);
  McapWriter& w = **writer;
  // A short schema text keeps the seeds small; the reader does not parse schema text.
  const std::uint16_t ros = w.AddSchema(kTfMessageSchemaName, kTfMessageSchemaEncoding, "geometry_msgs/TransformStamped[] transforms\n");
  const QosProfile qos = DefaultTfQos(true);
  const std::uint16_t tf = w.AddChannel(ros, "/tf", kMessageEncoding, {});
  const std::uint16_t tf_static =
      w.AddChannel(ros, "/tf_static", kMessageEncoding, {{kOfferedQosKey, ToOfferedQosYaml({&qos, 1})}});
  w.AddMetadata(kFramegraphMetadataName, {{kLatchedRepeatsKey, "every chunk"}});
  (void)w.WriteLatched(tf_static, 1, 1, kSecond, kSecond, Tf("base", "laser", 0, 0.2));
  for (int i = 0; i < messages; ++i) {
    const std::uint64_t t = kSecond + static_cast<std::uint64_t>(i) * kSecond / 10;
    (void)w.Write(tf, static_cast<std::uint32_t>(i + 1), t, t, Tf("odom", "base", static_cast<std::int32_t>(t / kSecond), i));
  }
  if (with_framegraph) {
    const std::uint16_t fg = w.AddSchema(kTransformBatchSchemaName, kTransformBatchSchemaEncoding, "struct X {};");
    const std::uint16_t fg_tf = w.AddChannel(fg, "framegraph/tf", kMessageEncoding, {});
    WireTransformBatch b;
    b.authority = "seed";
    b.transforms.push_back({{2, 0}, "map", "odom", 1, 2, 3, 1, 0, 0, 0});
    (void)w.Write(fg_tf, 1, 2 * kSecond, 2 * kSecond, EncodeWireTransformBatch(b));
  }
  if (with_other) {
    const std::uint16_t other = w.AddChannel(0, "/chatter", "json", {});
    const std::vector<std::uint8_t> j = {'{', '}'};
    (void)w.Write(other, 1, 3 * kSecond, 3 * kSecond, j);
  }
  (void)w.Close();
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: framegraph-make-mcap-seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const bool ok = Write(dir + "/empty.mcap", Build(1024, 0, false, false)) &&
                  Write(dir + "/one_chunk.mcap", Build(1 << 20, 5, true, true)) &&
                  Write(dir + "/many_chunks.mcap", Build(200, 12, true, false)) &&
                  Write(dir + "/tf_payload.cdr", Tf("map", "base_link", 1, 1));
  if (!ok) {
    std::fprintf(stderr, "framegraph-make-mcap-seeds: cannot write into %s\n", dir.c_str());
    return 1;
  }
  return 0;
}
