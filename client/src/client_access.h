#pragma once

// What the client library's own objects (subscriptions, broadcasters) need of a Client and its
// users must not see: its DDS participant. Client-internal, not installed; client.h only
// befriends it.

#include <dds/dds.h>

#include "framegraph/client/client.h"

namespace framegraph::client::internal {

struct ClientAccess {
  /// The Client's participant (valid while the Client lives).
  static dds_entity_t Participant(const Client& client);
};

}  // namespace framegraph::client::internal
