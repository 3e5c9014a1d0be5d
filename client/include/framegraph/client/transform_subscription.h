#pragma once

// framegraph::client::TransformSubscription — what a tf2 listener sees: every transform published
// on framegraph/tf and framegraph/tf_static, as core set requests, on arrival.

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "framegraph/core/requests.h"

namespace framegraph::client {

class Client;

/// Subscribes to framegraph/tf (KEEP_ALL, like the server's ingest) and framegraph/tf_static
/// (TRANSIENT_LOCAL: what static broadcasters published before it existed arrives too) and calls
/// `callback` once per published sample, with that sample's transforms: X_PC each, with is_static,
/// the stamp and the sample's authority as published, the quaternion raw (not validated; the
/// server's ingest validates). The callback runs on a Cyclone thread as each sample arrives, so
/// the arrival time is when it runs; keep it short. It needs no server.
///
/// Destroying it unsubscribes and waits for a callback that is running. Uses the client's
/// participant: destroy it before the Client. Non-copyable, non-movable (Cyclone holds `this`).
class TransformSubscription {
 public:
  using Callback = std::function<void(const std::vector<core::SetRequest>& transforms)>;

  /// Throws std::runtime_error (transport::DdsError) if the readers cannot be created.
  TransformSubscription(Client& client, Callback callback);
  ~TransformSubscription();
  TransformSubscription(const TransformSubscription&) = delete;
  TransformSubscription& operator=(const TransformSubscription&) = delete;

  /// Samples delivered so far (both topics).
  std::uint64_t received() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace framegraph::client
