#pragma once

// Builds small MCAP recordings in memory for the recording library's tests.

#include <cstdint>
#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/recording/cdr.h"
#include "framegraph/recording/mcap_writer.h"
#include "framegraph/recording/tf_channels.h"

namespace framegraph::recording::testing {

/// The bytes of a file that `fill` writes through a McapWriter with `options`.
inline std::vector<std::uint8_t> BuildFile(const std::function<void(McapWriter&)>& fill, McapWriterOptions options = {}) {
  std::vector<std::uint8_t> bytes;
  core::Result<std::unique_ptr<McapWriter>> writer = McapWriter::Create(std::make_unique<MemorySink>(bytes), options);
  EXPECT_TRUE(writer.ok());
  fill(**writer);
  const core::Status closed = (*writer)->Close();
  EXPECT_TRUE(closed.ok()) << closed.error().message;
  return bytes;
}

/// A TFMessage with one transform parent -> child at `sec`, translation (x, 0, 0), identity.
inline std::vector<std::uint8_t> TfPayload(const char* parent, const char* child, std::int32_t sec, double x,
                                           std::uint32_t nanosec = 0) {
  RosTfMessage m;
  RosTransformStamped t;
  t.stamp = {sec, nanosec};
  t.frame_id = parent;
  t.child_frame_id = child;
  t.tx = x;
  m.transforms.push_back(t);
  return EncodeRosTfMessage(m);
}

/// Channel ids of the standard tf channels, as AddTfChannels makes them.
struct TfChannels {
  std::uint16_t tf = 0;
  std::uint16_t tf_static = 0;
  std::uint16_t fg_tf = 0;
  std::uint16_t fg_tf_static = 0;
};

inline TfChannels AddTfChannels(McapWriter& w) {
  const std::uint16_t ros = w.AddSchema(kTfMessageSchemaName, kTfMessageSchemaEncoding, std::string(TfMessageDefinition()));
  const std::uint16_t fg =
      w.AddSchema(kTransformBatchSchemaName, kTransformBatchSchemaEncoding, std::string(FramegraphIdl()));
  TfChannels c;
  const QosProfile dynamic_qos = DefaultTfQos(false);
  const QosProfile static_qos = DefaultTfQos(true);
  c.tf = w.AddChannel(ros, "/tf", kMessageEncoding, {{kOfferedQosKey, ToOfferedQosYaml({&dynamic_qos, 1})}});
  c.tf_static = w.AddChannel(ros, "/tf_static", kMessageEncoding, {{kOfferedQosKey, ToOfferedQosYaml({&static_qos, 1})}});
  c.fg_tf = w.AddChannel(fg, "framegraph/tf", kMessageEncoding, {});
  c.fg_tf_static = w.AddChannel(fg, "framegraph/tf_static", kMessageEncoding, {});
  w.AddMetadata(kFramegraphMetadataName, {{kLatchedRepeatsKey, "test"}});
  return c;
}

constexpr std::uint64_t kSecond = 1'000'000'000;

}  // namespace framegraph::recording::testing
