#pragma once

// framegraph::client::Broadcaster and StaticBroadcaster — publish transforms on framegraph/tf and
// framegraph/tf_static, as tf2_ros's TransformBroadcaster and StaticTransformBroadcaster do on
// /tf and /tf_static. The server ingests them without an acknowledgement (use Client::Set for one).

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "framegraph/client/client.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/time.h"

namespace framegraph::client {

/// A SetRequest from a RigidTransform: X_PC, child C's pose in parent P (the quaternion carried
/// as is).
core::SetRequest MakeSet(const std::string& parent, const std::string& child, core::TimePoint stamp,
                         const core::RigidTransform& X_PC, bool is_static);

/// The writer QoS of a Broadcaster. The default is tf2_ros's TransformBroadcaster: RELIABLE,
/// VOLATILE, KEEP_LAST 100, so a reader that falls behind loses the oldest unacknowledged samples.
struct BroadcasterQos {
  /// KEEP_LAST depth; 0 = KEEP_ALL, where a reader that falls behind flow-controls the writer
  /// instead (a send blocks, up to max_blocking) and nothing is lost.
  int history_depth = 100;
  /// How long a send may block on a full history before it fails.
  std::chrono::milliseconds max_blocking{1000};
};

/// Publishes dynamic transforms on framegraph/tf (by default RELIABLE, VOLATILE, KEEP_LAST 100,
/// like tf2_ros::TransformBroadcaster). Thread-safe. Uses the client's participant: keep the Client
/// alive longer. Non-copyable, non-movable.
class Broadcaster {
 public:
  /// Throws std::invalid_argument on a negative depth or blocking time, std::runtime_error
  /// (transport::DdsError) if the writer cannot be created.
  explicit Broadcaster(Client& client, std::string authority = "broadcaster", BroadcasterQos qos = {});
  ~Broadcaster();
  Broadcaster(const Broadcaster&) = delete;
  Broadcaster& operator=(const Broadcaster&) = delete;

  /// One sample carrying all `transforms` (X_PC each). Throws std::invalid_argument for a value
  /// the wire cannot carry (a stamp outside int32 seconds, a NUL in a name) and std::runtime_error
  /// (transport::DdsError) when the write fails.
  void SendTransforms(const std::vector<core::SetRequest>& transforms);
  void SendTransform(const std::string& parent, const std::string& child, core::TimePoint stamp,
                     const core::RigidTransform& X_PC);
  /// Whether a reader (a server) has matched the writer.
  bool Matched() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// Publishes static transforms on framegraph/tf_static, like tf2_ros::StaticTransformBroadcaster:
/// it keeps the full set (one entry per child) and republishes all of it on every change, on a
/// RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 writer, so late joiners (a server started later) get it.
/// Thread-safe. Uses the client's participant: keep the Client alive longer.
class StaticBroadcaster {
 public:
  /// Throws std::runtime_error (transport::DdsError) if the writer cannot be created.
  explicit StaticBroadcaster(Client& client, std::string authority = "static_broadcaster");
  ~StaticBroadcaster();
  StaticBroadcaster(const StaticBroadcaster&) = delete;
  StaticBroadcaster& operator=(const StaticBroadcaster&) = delete;

  /// Adds or replaces (by child) `transforms` and republishes the whole set. Throws as
  /// Broadcaster::SendTransforms; a refused set leaves the kept set unchanged.
  void SendTransforms(const std::vector<core::SetRequest>& transforms);
  void SendTransform(const std::string& parent, const std::string& child, const core::RigidTransform& X_PC);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace framegraph::client
