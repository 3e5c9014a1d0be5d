#pragma once

#include <chrono>
#include <cstddef>

#include "framegraph/config.pb.h"
#include "framegraph/core/time.h"
#include "framegraph/server/catch_up.h"
#include "framegraph/server/dispatcher.h"
#include "framegraph/server/work_queue.h"
#include "framegraph/transport/server_channel.h"

namespace framegraph::server {

/// Every bound and period of the server, with the config's values or the defaults applied in one
/// place (config.proto documents each). ParseConfig() has already refused out-of-range values.
struct ServerLimits {
  core::Duration cache_time = std::chrono::seconds(10);
  core::Duration frame_expiry{};  ///< zero: frames never expire
  std::chrono::milliseconds stats_period{1000};
  std::size_t max_frames = 100000;
  std::size_t max_frame_name_bytes = 1024;
  std::size_t max_pose_streams = 1024;
  std::size_t max_reply_bytes = 16u << 20;
  DispatchLimits dispatch;
  WorkQueue::Options work;
  transport::ServerChannel::Options channel;
  CatchUpOptions catch_up;
};

ServerLimits LimitsFrom(const config::ServerConfig& config);

}  // namespace framegraph::server
