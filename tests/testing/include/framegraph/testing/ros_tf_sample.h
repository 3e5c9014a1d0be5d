#pragma once

// A ROS 2 TFMessage sample for dds_write, laid out as rmw_cyclonedds lays it out (idl/ros2_tf.idl),
// built from the recording library's plain-value TFMessage. For tests and benchmarks that play a
// ROS 2 publisher; needs framegraph::idl and framegraph::recording.

#include <vector>

#include "framegraph/recording/cdr.h"
#include "ros2_tf.h"

namespace framegraph::testing {

/// Borrows the strings of `message`: keep it alive and unchanged while the sample is used.
class RosTfSample {
 public:
  explicit RosTfSample(const recording::RosTfMessage& message) {
    for (const recording::RosTransformStamped& t : message.transforms) {
      geometry_msgs_msg_dds__TransformStamped_ s{};
      s.header.stamp = {t.stamp.sec, t.stamp.nanosec};
      s.header.frame_id = const_cast<char*>(t.frame_id.c_str());
      s.child_frame_id = const_cast<char*>(t.child_frame_id.c_str());
      s.transform.translation = {t.tx, t.ty, t.tz};
      s.transform.rotation = {t.qx, t.qy, t.qz, t.qw};
      items_.push_back(s);
    }
    sample_.transforms._buffer = items_.data();
    sample_.transforms._length = sample_.transforms._maximum = static_cast<std::uint32_t>(items_.size());
  }
  RosTfSample(const RosTfSample&) = delete;
  RosTfSample& operator=(const RosTfSample&) = delete;
  RosTfSample(RosTfSample&& other) noexcept : items_(std::move(other.items_)), sample_(other.sample_) {
    sample_.transforms._buffer = items_.data();
  }
  const tf2_msgs_msg_dds__TFMessage_* get() const { return &sample_; }

 private:
  std::vector<geometry_msgs_msg_dds__TransformStamped_> items_;
  tf2_msgs_msg_dds__TFMessage_ sample_{};
};

}  // namespace framegraph::testing
