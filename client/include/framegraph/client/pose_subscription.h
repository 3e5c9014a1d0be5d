#pragma once

// framegraph::client::PoseSubscription — a live subscription to one of framegraphd's pose streams
// (topic framegraph/pose), made by Client::SubscribePose.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "framegraph/core/service.h"

namespace framegraph::client {

class Client;

/// One sample of a pose stream: X_target_source at stamp. `seq` grows with the stamp and is the
/// same number from every server replica (docs/reliability.md, "Pose streams").
using PoseUpdate = core::PoseStreamSample;

/// Calls its callback, on a Cyclone thread, for each sample of one stream (the stream's last
/// sample first, if there is one: the topic is TRANSIENT_LOCAL). A reader-side filter on the
/// stream name keeps other streams' samples out of its cache. Samples whose seq is not greater
/// than the last one delivered are dropped (a replica taking over the stream may repeat one), so
/// the callback never sees a duplicate or an older sample. Destroying it unsubscribes and
/// waits for a callback that is running. Non-copyable, non-movable (Cyclone holds `this`).
class PoseSubscription {
 public:
  /// Throws std::runtime_error (transport::DdsError) if the reader cannot be created.
  PoseSubscription(Client& client, std::string name, std::function<void(const PoseUpdate&)> callback);
  ~PoseSubscription();
  PoseSubscription(const PoseSubscription&) = delete;
  PoseSubscription& operator=(const PoseSubscription&) = delete;

  /// Samples delivered so far.
  std::uint64_t received() const;
  /// Samples dropped as not newer than the last delivered (duplicates from a replica switch).
  std::uint64_t dropped() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace framegraph::client
