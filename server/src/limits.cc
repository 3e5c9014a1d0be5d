#include "framegraph/server/limits.h"

namespace framegraph::server {
namespace {

core::Duration Seconds(double s) {
  return std::chrono::duration_cast<core::Duration>(std::chrono::duration<double>(s));
}

}  // namespace

ServerLimits LimitsFrom(const config::ServerConfig& config) {
  ServerLimits l;
  if (config.has_cache_time_s()) l.cache_time = Seconds(config.cache_time_s());
  l.frame_expiry = Seconds(config.frame_expiry_s());
  if (config.has_stats_period_ms()) l.stats_period = std::chrono::milliseconds(config.stats_period_ms());
  if (config.has_worker_threads()) l.work.threads = config.worker_threads();
  if (config.has_worker_nice()) l.work.nice = config.worker_nice();
  // The reply channel's decoder thread does the first part of the same queued work (decoding big
  // requests), so it runs at the workers' priority.
  l.channel.decoder_nice = l.work.nice;
  if (config.has_replica_discovery_ms()) l.catch_up.discovery = std::chrono::milliseconds(config.replica_discovery_ms());
  if (config.has_replica_catch_up_ms()) l.catch_up.max_wait = std::chrono::milliseconds(config.replica_catch_up_ms());

  const config::Limits& c = config.limits();
  if (c.has_max_frames()) l.max_frames = c.max_frames();
  if (c.has_max_frame_name_bytes()) l.max_frame_name_bytes = c.max_frame_name_bytes();
  if (c.has_max_clients()) l.channel.max_clients = c.max_clients();
  if (c.has_max_pending_waits()) l.dispatch.max_pending_waits = c.max_pending_waits();
  if (c.has_max_pending_waits_per_client()) l.dispatch.max_pending_waits_per_client = c.max_pending_waits_per_client();
  if (c.has_max_wait_timeout_s()) l.dispatch.max_wait_timeout = Seconds(c.max_wait_timeout_s());
  if (c.has_max_queued_ops()) l.work.max_ops = c.max_queued_ops();
  if (c.has_max_queued_ops_per_client()) l.work.max_ops_per_client = c.max_queued_ops_per_client();
  if (c.has_max_reply_bytes()) l.max_reply_bytes = static_cast<std::size_t>(c.max_reply_bytes());
  if (c.has_max_pose_streams()) l.max_pose_streams = c.max_pose_streams();
  if (c.has_future_stamp_tolerance_s()) l.dispatch.future_stamp_tolerance = Seconds(c.future_stamp_tolerance_s());
  return l;
}

}  // namespace framegraph::server
