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
  // The algebra's lists: up to 8 items (the size bound itself is checked by Execute, not here).
  template <typename Sequence, typename Element, typename Make>
  void List(Sequence& seq, std::deque<std::vector<Element>>& store, Make make) {
    auto& items = store.emplace_back();
    const std::uint32_t n = U32(8);
    for (std::uint32_t i = 0; i < n && more(); ++i) items.push_back(make());
    seq._length = seq._maximum = static_cast<std::uint32_t>(items.size());
    seq._buffer = items.data();
    seq._release = false;
  }
  framegraph_wire_RepOutput Output() { return {U32(7), Str(), Bool()}; }
  framegraph_wire_RepPose Pose() { return {Vec(), Rep()}; }
  template <typename Sequence>
  void Reps(Sequence& seq) {
    List(seq, reps_, [this] { return Rep(); });
  }
  template <typename Sequence>
  void Numbers(Sequence& seq) {
    List(seq, numbers_, [this] { return in_.ConsumeBool() ? in_.ConsumeProbability<double>() : Num(); });
  }

  framegraph_wire_Op Op() {
    framegraph_wire_Op op{};
    op._d = U32(24);  // 0, 23 and 24 are not kinds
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
      case 14:
        Reps(u.compose.rotations);
        u.compose.output = Output();
        break;
      case 15: u.inverse = {Rep(), Output()}; break;
      case 16:
        u.apply.rotation = Rep();
        List(u.apply.vectors, vectors_, [this] { return Vec(); });
        break;
      case 17:
        u.slerp.a = Rep();
        u.slerp.b = Rep();
        Numbers(u.slerp.t);
        u.slerp.output = Output();
        break;
      case 18: u.angle = {Rep(), Rep()}; break;
      case 19:
        Reps(u.mean.rotations);
        if (in_.ConsumeBool()) {
          auto& w = weights_.emplace_back();
          w = framegraph_wire_MeanWeights{};
          Numbers(w.values);
          u.mean.weights._length = u.mean.weights._maximum = 1;
          u.mean.weights._buffer = &w;
        }
        u.mean.output = Output();
        break;
      case 20:
        List(u.compose_poses.poses, poses_, [this] { return Pose(); });
        u.compose_poses.output = Output();
        break;
      case 21: u.inverse_pose = {Pose(), Output()}; break;
      case 22:
        u.interpolate.a = Pose();
        u.interpolate.b = Pose();
        Numbers(u.interpolate.t);
        u.interpolate.output = Output();
        break;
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
  std::deque<std::vector<framegraph_wire_RotationRep>> reps_;
  std::deque<std::vector<framegraph_wire_Vec3>> vectors_;
  std::deque<std::vector<double>> numbers_;
  std::deque<std::vector<framegraph_wire_RepPose>> poses_;
  std::deque<framegraph_wire_MeanWeights> weights_;
};

}  // namespace framegraph::fuzz
