#pragma once

// Builds framegraph's DDS wire samples (idl/framegraph.idl, idl/ros2_tf.idl) from fuzz input, for
// the structured fuzz targets: what a hostile peer can put in a sample after Cyclone's CDR
// deserialiser has accepted it — any discriminator, any number (NaN, infinities, huge), any
// bytes in a string (its C string ends at the first NUL, as Cyclone hands it over), any length of
// sequence up to a bound. Strings and arrays live in the Arena until it is destroyed.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "framegraph.h"
#include "ros2_tf.h"

namespace framegraph::fuzz {

class Arena {
 public:
  explicit Arena(FuzzedDataProvider& in) : in_(in) {}

  char* Str() {
    // Mostly short, frame-like names; sometimes anything.
    std::string s;
    switch (in_.ConsumeIntegralInRange<int>(0, 5)) {
      case 0: s = ""; break;
      case 1: s = "world"; break;
      case 2: s = "base"; break;
      case 3: s = "arm"; break;
      default: s = in_.ConsumeRandomLengthString(64); break;
    }
    return strings_.emplace_back(std::move(s)).data();
  }
  double Num() {
    switch (in_.ConsumeIntegralInRange<int>(0, 9)) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return std::numeric_limits<double>::infinity();
      case 2: return -std::numeric_limits<double>::infinity();
      case 3: return 1e308;
      case 4: return 0;
      default: return in_.ConsumeFloatingPoint<double>();
    }
  }
  bool Bool() { return in_.ConsumeBool(); }
  std::uint32_t U32(std::uint32_t max = std::numeric_limits<std::uint32_t>::max()) {
    return in_.ConsumeIntegralInRange<std::uint32_t>(0, max);
  }
  framegraph_wire_TimeValue Time() {
    if (in_.ConsumeBool()) return {in_.ConsumeIntegralInRange<std::int32_t>(0, 20), 0};  // inside the data
    return {in_.ConsumeIntegral<std::int32_t>(), in_.ConsumeIntegral<std::uint32_t>()};  // nanosec may be >= 1e9
  }
  framegraph_wire_Vec3 Vec() { return {Num(), Num(), Num()}; }
  framegraph_wire_Quat Quat() {
    if (in_.ConsumeBool()) return {1, 0, 0, 0};
    return {Num(), Num(), Num(), Num()};
  }
  framegraph_wire_Transform3 Xform() { return {Vec(), Quat()}; }

  framegraph_wire_QueryArgs Query() {
    framegraph_wire_QueryArgs q{};
    q.target = Str();
    q.source = Str();
    q.time = Time();
    if (in_.ConsumeBool()) {
      auto& travel = travels_.emplace_back();
      travel.source_time = Time();
      travel.fixed_frame = Str();
      q.time_travel._length = q.time_travel._maximum = 1;
      q.time_travel._buffer = &travel;
    }
    return q;
  }
  framegraph_wire_RotationRep Rep() {
    framegraph_wire_RotationRep r{};
    r._d = U32(7);  // 6 and 7 are not kinds
    switch (r._d) {
      case 0: r._u.quaternion = Quat(); break;
      case 1: r._u.matrix = {Num(), Num(), Num(), Num(), Num(), Num(), Num(), Num(), Num()}; break;
      case 2: r._u.euler = {Str(), Num(), Num(), Num(), Bool()}; break;
      case 3: r._u.rpy = {Num(), Num(), Num(), Bool()}; break;
      case 4: r._u.axis_angle = {Vec(), Num(), Bool()}; break;
      case 5: r._u.rotation_vector = Vec(); break;
      default: break;
    }
    return r;
  }
  framegraph_wire_Op Op() {
    framegraph_wire_Op op{};
    op._d = U32(15);  // 0, 14 and 15 are not kinds
    auto& u = op._u;
    switch (op._d) {
      case 1: u.set_transform = {Str(), Str(), Time(), Bool(), Xform(), Str()}; break;
      case 2: u.lookup = Query(); break;
      case 3: u.can_transform = Query(); break;
      case 4: u.transform_point = {Query(), Vec()}; break;
      case 5: u.transform_pose = {Query(), Xform()}; break;
      case 7: u.convert = {Rep(), U32(7), Str(), Bool()}; break;
      case 8: u.wait_for_transform = {Query(), U32()}; break;
      case 10: u.create_stream = {Str(), Str(), Str(), Num()}; break;
      case 11: u.delete_stream.stream_name = Str(); break;
      default: break;
    }
    return op;
  }
  framegraph_wire_StampedTransform Stamped() { return {Time(), Str(), Str(), Xform()}; }
  geometry_msgs_msg_dds__TransformStamped_ RosStamped() {
    geometry_msgs_msg_dds__TransformStamped_ t{};
    const auto time = Time();
    t.header.stamp = {time.sec, time.nanosec};
    t.header.frame_id = Str();
    t.child_frame_id = Str();
    t.transform.translation = {Num(), Num(), Num()};
    const auto q = Quat();
    t.transform.rotation = {q.x, q.y, q.z, q.w};
    return t;
  }
  bool more() const { return in_.remaining_bytes() > 0; }

 private:
  FuzzedDataProvider& in_;
  std::deque<std::string> strings_;  // deque: pointers into it stay valid as it grows
  std::deque<framegraph_wire_TimeTravelArgs> travels_;
};

}  // namespace framegraph::fuzz
