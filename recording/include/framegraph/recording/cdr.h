#pragma once

// A bounds-checked CDR codec for the two transform message types framegraph records:
//  - ROS 2's tf2_msgs/msg/TFMessage (idl/ros2_tf.idl), on rt/tf and rt/tf_static;
//  - framegraph's framegraph::wire::TransformBatch (idl/framegraph.idl), on framegraph/tf(_static).
//
// Payloads are whole serialized samples as DDS carries them: a 4-byte encapsulation header
// (representation id, big-endian, then two option bytes) and the body. Accepted representations:
// CDR_BE / CDR_LE (XCDR1, what rmw_cyclonedds and Cyclone use for @final types) and PLAIN_CDR2
// BE / LE (XCDR2 of a @final type: the same layout with 8-byte values aligned to 4). Alignment is
// relative to the body's first byte. Both types are @final, so there is no DHEADER.
//
// Decoding trusts nothing: every length is checked against the bytes left, a string must end in
// its NUL, a sequence may not claim more elements than its bytes could hold, and more than 3
// bytes after the last field (alignment padding) is an error. Every error is kParse and names the
// payload offset, e.g. "cdr: string child_frame_id at payload offset 24 claims 4294967295 bytes,
// 52 are left".

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "framegraph/core/result.h"

namespace framegraph::recording {

/// The representation identifiers of the encapsulation header (DDS-XTypes 1.3, 7.6.3.1.2).
enum class CdrEncoding : std::uint16_t {
  kCdrBe = 0x0000,
  kCdrLe = 0x0001,
  kCdr2Be = 0x0006,
  kCdr2Le = 0x0007,
};

/// builtin_interfaces/Time: nanosec in [0, 1e9) on the wire when the publisher is well behaved.
struct RosTime {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  friend bool operator==(const RosTime&, const RosTime&) = default;
};

/// geometry_msgs/TransformStamped: X_PC with P = frame_id, C = child_frame_id. Quaternion in
/// ROS order (x, y, z, w).
struct RosTransformStamped {
  RosTime stamp;
  std::string frame_id;
  std::string child_frame_id;
  double tx = 0, ty = 0, tz = 0;
  double qx = 0, qy = 0, qz = 0, qw = 1;
  friend bool operator==(const RosTransformStamped&, const RosTransformStamped&) = default;
};

/// tf2_msgs/msg/TFMessage.
struct RosTfMessage {
  std::vector<RosTransformStamped> transforms;
  friend bool operator==(const RosTfMessage&, const RosTfMessage&) = default;
};

/// framegraph::wire::StampedTransform: X_PC, quaternion in wire order (w, x, y, z).
struct WireStampedTransform {
  RosTime stamp;  // framegraph::wire::TimeValue has the same layout
  std::string parent_frame;
  std::string child_frame;
  double tx = 0, ty = 0, tz = 0;
  double qw = 1, qx = 0, qy = 0, qz = 0;
  friend bool operator==(const WireStampedTransform&, const WireStampedTransform&) = default;
};

/// framegraph::wire::TransformBatch.
struct WireTransformBatch {
  std::string authority;
  std::vector<WireStampedTransform> transforms;
  friend bool operator==(const WireTransformBatch&, const WireTransformBatch&) = default;
};

/// Most transforms one decoded sample may hold (transport::kMaxTransformsPerSample's value):
/// more is an error rather than an allocation an attacker chooses.
inline constexpr std::uint32_t kMaxCdrTransforms = 65536;

core::Result<RosTfMessage> DecodeRosTfMessage(std::span<const std::uint8_t> payload);
core::Result<WireTransformBatch> DecodeWireTransformBatch(std::span<const std::uint8_t> payload);

/// Serialises with the encapsulation header, exactly as Cyclone does for these @final types
/// (options 0, no trailing padding).
std::vector<std::uint8_t> EncodeRosTfMessage(const RosTfMessage& message, CdrEncoding encoding = CdrEncoding::kCdrLe);
std::vector<std::uint8_t> EncodeWireTransformBatch(const WireTransformBatch& batch,
                                                   CdrEncoding encoding = CdrEncoding::kCdrLe);

}  // namespace framegraph::recording
