// framegraphd's wiring: which object does what, on which thread. The logic lives in the parts:
// dispatcher.cc (what each op means), ingest.cc (transforms in), pose_streams.cc, stats.cc,
// scheduler.cc (timers), work_queue.cc (fair queued work), and transport's server_channel.cc
// (requests in, replies out, client state).
#include "framegraph/server/server.h"

#include <malloc.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include "framegraph.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/server/dispatcher.h"
#include "framegraph/server/ingest.h"
#include "framegraph/server/limits.h"
#include "framegraph/server/pose_streams.h"
#include "framegraph/server/scheduler.h"
#include "framegraph/server/snapshot.h"
#include "framegraph/server/stats.h"
#include "framegraph/server/work_queue.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/server_channel.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::server {
namespace {

using Clock = std::chrono::steady_clock;

transport::Guid128 ToGuid(const ClientId& c) { return transport::Guid128{c.hi, c.lo}; }
ClientId ToClient(const transport::Guid128& g) { return ClientId{g.hi, g.lo}; }

core::FrameGraphOptions GraphOptions(const ServerLimits& limits) {
  core::FrameGraphOptions o;
  o.cache_time = limits.cache_time;
  return o;
}

/// Whether a single op is answered on the receive thread (cheap and bounded) or queued for a
/// worker: its reply can be large (every frame, the whole tree as text), or, with a snapshot, it
/// waits for a disk write (a set, a stream change), which must never hold the receive thread.
bool AnsweredInline(const core::ServiceOp& op, bool durable) {
  if (std::holds_alternative<core::GraphOp>(op)) return false;
  if (durable && (std::holds_alternative<core::CreateStreamOp>(op) || std::holds_alternative<core::DeleteStreamOp>(op))) {
    return false;
  }
  const auto* request = std::get_if<core::Request>(&op);
  if (request == nullptr) return true;
  if (durable && std::holds_alternative<core::SetRequest>(*request)) return false;
  return !std::holds_alternative<core::FramesRequest>(*request);
}

}  // namespace

class Server::Impl final : public Responder, public StatsSource, public PoseSink, public AcceptedChanges {
 public:
  Impl(const config::ServerConfig& cfg, Loggers loggers);
  ~Impl() override { Stop(); }
  void Stop();

  // Responder: every answer, inline, queued or deferred, leaves through here.
  void Respond(const RequestContext& request, std::vector<core::ServiceResult> results) override;
  // StatsSource: the stats op and framegraph/stats.
  core::StatsSnapshot Snapshot() override;
  // PoseSink: framegraph/pose.
  void Publish(const core::PoseStreamSample& sample) override;
  void End(const std::string& stream) override;
  // AcceptedChanges: durable before acknowledged.
  core::Status SetAccepted(const core::SetRequest& set) override;
  core::Status StreamCreated(const core::CreateStreamOp& op) override;
  core::Status StreamDeleted(const core::DeleteStreamOp& op) override;

 private:
  void OnRequest(transport::IncomingRequest&& request);
  void OnClientGone(const transport::Guid128& client);
  /// Queues `ops` (one request) for the workers; answers "server busy" when the caps say no.
  void Queue(const RequestContext& ctx, std::vector<core::Result<core::ServiceOp>> ops);
  void PublishStats();
  void ExpireFrames();
  /// The snapshot's transforms and pose streams back into the graph (before anything can ask).
  void Restore();

  const config::ServerConfig cfg_;
  const ServerLimits limits_;
  std::shared_ptr<spdlog::logger> log_;
  core::FrameGraph graph_;
  StatsCollector stats_;
  std::atomic<bool> stopped_{false};

  // DDS and threads last: they call into everything above. Stop() tears them down first.
  transport::Participant participant_;
  std::string server_id_;
  DurableState durable_;
  transport::Entity pose_topic_;
  transport::Entity pose_writer_;
  transport::Entity stats_topic_;
  transport::Entity stats_writer_;
  Scheduler scheduler_;
  PoseStreams streams_;
  Dispatcher dispatcher_;
  WorkQueue work_;
  ClientShares shares_;
  std::unique_ptr<transport::ServerChannel> channel_;
  std::unique_ptr<Ingest> ingest_;
};

Server::Impl::Impl(const config::ServerConfig& cfg, Loggers loggers)
    : cfg_(cfg),
      limits_(LimitsFrom(cfg)),
      log_(loggers.server ? loggers.server : std::make_shared<spdlog::logger>("framegraph.server")),
      graph_(GraphOptions(limits_)),
      participant_(static_cast<dds_domainid_t>(cfg.domain_id()), cfg.cyclone_config_file()),
      server_id_(transport::ToString(transport::EntityGuid(participant_.get()))),
      durable_(cfg.snapshot_path(), server_id_, log_),
      scheduler_(log_),
      streams_(graph_, *this, scheduler_, limits_.max_pose_streams),
      dispatcher_(graph_, streams_, *this, scheduler_, *this, limits_.dispatch, {}, this),
      work_(limits_.work, log_) {
  // Static transforms from the config, before anything can ask.
  for (const auto& t : cfg_.static_transforms()) {
    core::SetRequest s;
    s.parent = t.parent();
    s.child = t.child();
    s.is_static = true;
    s.p_PoCo_P = {t.translation().x(), t.translation().y(), t.translation().z()};
    if (t.has_rotation()) s.q_PC = {t.rotation().w(), t.rotation().x(), t.rotation().y(), t.rotation().z()};
    s.authority = "config";
    core::Reply r = core::Execute(graph_, core::Request(s));
    if (const auto* e = std::get_if<core::Error>(&r)) {
      throw std::invalid_argument("config: static transform " + t.parent() + " -> " + t.child() + ": " + e->message);
    }
  }

  pose_topic_ = transport::CreateTopic(participant_.get(), &framegraph_wire_PoseSample_desc, transport::kPoseTopic);
  pose_writer_ = transport::Entity(
      dds_create_writer(participant_.get(), pose_topic_.get(), transport::PoseWriterQos().get(), nullptr),
      "dds_create_writer(pose)");
  stats_topic_ = transport::CreateTopic(participant_.get(), &framegraph_wire_Stats_desc, transport::kStatsTopic);
  stats_writer_ = transport::Entity(
      dds_create_writer(participant_.get(), stats_topic_.get(), transport::StatsWriterQos().get(), nullptr),
      "dds_create_writer(stats)");

  for (const auto& s : cfg_.pose_streams()) {
    core::Status st = streams_.Create(core::CreateStreamOp{s.name(), s.target(), s.source(), s.rate_hz()});
    if (!st) throw std::invalid_argument("config: pose stream '" + s.name() + "': " + st.error().message);
  }
  Restore();

  channel_ = std::make_unique<transport::ServerChannel>(
      participant_.get(), limits_.channel, [this](transport::IncomingRequest&& r) { OnRequest(std::move(r)); },
      [this](const transport::Guid128& client) { OnClientGone(client); });

  Ingest::Options ingest_options;
  ingest_options.ros2 = !cfg_.has_ros2_interop() || cfg_.ros2_interop();
  ingest_options.future_stamp_tolerance = limits_.dispatch.future_stamp_tolerance;
  ingest_ = std::make_unique<Ingest>(participant_.get(), graph_, ingest_options, [this] { streams_.GraphChanged(); },
                                     log_);

  scheduler_.At(Clock::now() + limits_.stats_period, [this] { PublishStats(); });
  if (limits_.frame_expiry > core::Duration::zero()) {
    scheduler_.At(Clock::now() + std::chrono::seconds(1), [this] { ExpireFrames(); });
  }
  log_->info("framegraphd {} serving on domain {} ({} static transforms, {} pose streams, ROS 2 interop {})",
             server_id_, cfg_.domain_id(), cfg_.static_transforms_size(), cfg_.pose_streams_size(),
             ingest_options.ros2 ? "on" : "off");
}

void Server::Impl::Stop() {
  if (stopped_.exchange(true)) return;
  // Inputs first (dds_delete waits for running listeners): no more sets, then no more queued
  // work or timers, then the channel the answers go through.
  const std::uint64_t transforms = ingest_ ? ingest_->transforms() : 0;
  ingest_.reset();
  work_.Stop();
  scheduler_.Stop();
  dispatcher_.CancelAllWaits();
  channel_.reset();
  log_->info("framegraphd stopped: {} requests, {} transforms ingested", stats_.requests.requests.load(),
             transforms);
}

// ---- requests ------------------------------------------------------------------------------
void Server::Impl::OnRequest(transport::IncomingRequest&& request) {
  const RequestContext ctx{ToClient(request.client), request.seq, request.received};
  stats_.requests.requests.fetch_add(1, std::memory_order_relaxed);
  const std::uint32_t n = request.declared_ops;
  if (n == 0 || n > transport::kMaxBatchOps) {
    Respond(ctx, {core::Reply(core::InvalidArgument(
                     n == 0 ? std::string("request holds no ops")
                            : "batch of " + std::to_string(n) + " ops exceeds the limit of " +
                                  std::to_string(transport::kMaxBatchOps)))});
    return;
  }
  stats_.requests.ops.fetch_add(n, std::memory_order_relaxed);
  if (n == 1) {
    const core::Result<core::ServiceOp>& op = request.ops.front();
    if (!op) {
      Respond(ctx, {core::Reply(op.error())});
      return;
    }
    // The fast path: answered right here on the receive thread, no hand-off (a wake-up costs
    // about a whole DDS round trip on the target machine). A client that has work queued, or
    // that sends far more than its share while others wait, queues instead: its requests then
    // take turns with everybody else's on the low-priority workers.
    if (AnsweredInline(*op, durable_.durable()) && !work_.HasWork(ctx.client) && shares_.Count(ctx.client, Clock::now())) {
      if (std::optional<core::ServiceResult> r = dispatcher_.Dispatch(*op, ctx)) Respond(ctx, {std::move(*r)});
      return;
    }
  }
  Queue(ctx, std::move(request.ops));
}

void Server::Impl::Queue(const RequestContext& ctx, std::vector<core::Result<core::ServiceOp>> ops) {
  stats_.requests.queued.fetch_add(1, std::memory_order_relaxed);
  const std::size_t n = ops.size();
  struct Job {
    RequestContext ctx;
    std::vector<core::Result<core::ServiceOp>> ops;
    std::vector<core::ServiceResult> results;
  };
  auto job = std::make_shared<Job>(Job{ctx, std::move(ops), {}});
  WorkQueue::Step step = [this, job](std::size_t budget) -> std::size_t {
    if (job->ops.size() == 1) {
      // A single op (of a client over its share, or a big reply): answered as inline would be.
      const core::Result<core::ServiceOp>& op = job->ops.front();
      std::optional<core::ServiceResult> r = op ? dispatcher_.Dispatch(*op, job->ctx) : core::Reply(op.error());
      if (r) Respond(job->ctx, {std::move(*r)});
      return 0;
    }
    job->results.reserve(job->ops.size());
    const std::size_t end = std::min(job->ops.size(), job->results.size() + budget);
    while (job->results.size() < end) job->results.push_back(dispatcher_.DispatchInBatch(job->ops[job->results.size()]));
    const std::size_t left = job->ops.size() - job->results.size();
    if (left == 0) Respond(job->ctx, std::move(job->results));
    return left;
  };
  const WorkQueue::Admission admission = work_.Submit(ctx.client, n, std::move(step));
  if (admission == WorkQueue::Admission::kQueued) return;
  stats_.requests.busy.fetch_add(1, std::memory_order_relaxed);
  std::string why;
  switch (admission) {
    case WorkQueue::Admission::kClientFull:
      why = "server busy: this client already has queued work near its limit of " +
            std::to_string(work_.options().max_ops_per_client) + " ops (maxQueuedOpsPerClient); retry later";
      break;
    case WorkQueue::Admission::kQueueFull:
      why = "server busy: " + std::to_string(work_.options().max_ops) +
            " ops are queued in total (maxQueuedOps); retry later";
      break;
    case WorkQueue::Admission::kStopped:
    case WorkQueue::Admission::kQueued:
      why = "server stopping";
      break;
  }
  std::vector<core::ServiceResult> busy(n, core::ServiceResult(core::Reply(core::InvalidArgument(why))));
  Respond(ctx, std::move(busy));
}

void Server::Impl::Respond(const RequestContext& request, std::vector<core::ServiceResult> results) {
  // The reply size cap: results past it become errors that say so, in place, so a batch keeps
  // one result per op and the client learns what to split. Errors do not count: a reply always
  // carries one result per op, and an error's size is bounded by its text (names are capped).
  std::size_t bytes = 0;
  std::uint64_t errors = 0;
  for (auto& r : results) {
    if (!core::IsError(r)) bytes += transport::WireSize(r);
    if (bytes > limits_.max_reply_bytes) {
      r = core::Reply(core::InvalidArgument("reply of more than " + std::to_string(limits_.max_reply_bytes) +
                                            " bytes (maxReplyBytes): ask for less, or split the batch"));
    }
    errors += core::IsError(r) ? 1u : 0u;
  }
  if (errors != 0) stats_.requests.errors.fetch_add(errors, std::memory_order_relaxed);
  transport::ServerChannel* channel = channel_.get();
  if (channel == nullptr) return;
  channel->Reply(ToGuid(request.client), request.seq, std::move(results));
  stats_.latency.Record(Clock::now() - request.received);
}

void Server::Impl::OnClientGone(const transport::Guid128& client) {
  // Whatever the client left behind goes with it: its waits, its queued work, its share.
  const ClientId id = ToClient(client);
  dispatcher_.ForgetClient(id);
  work_.Forget(id);
  shares_.Forget(id);
}

// ---- durable state ---------------------------------------------------------------------------
void Server::Impl::Restore() {
  if (!durable_.durable()) return;
  if (cfg_.discard_snapshot()) {
    log_->warn("snapshot {} discarded (--discard-snapshot): starting without it; the next save replaces it",
               durable_.path());
    return;
  }
  const std::optional<snapshot::Snapshot> s = LoadSnapshot(durable_.path());  // throws naming the file
  if (!s) {
    log_->info("no snapshot at {} yet: starting empty", durable_.path());
    return;
  }
  std::size_t transforms = 0, streams = 0;
  for (const core::SetRequest& set : TransformsOf(*s)) {
    core::Reply r = core::Execute(graph_, core::Request(set));
    if (const auto* e = std::get_if<core::Error>(&r)) {
      throw std::runtime_error("snapshot '" + durable_.path() + "': transform " + set.parent + " -> " + set.child +
                               ": " + e->message);
    }
    durable_.RecordSet(set);
    ++transforms;
  }
  for (const core::CreateStreamOp& op : StreamsOf(*s)) {
    if (core::Status st = streams_.Create(op); !st) {
      log_->warn("snapshot: pose stream '{}' not restored: {}", op.name, st.error().message);
      continue;
    }
    durable_.RecordStreamCreated(op);
    ++streams;
  }
  log_->info("restored {} transforms and {} pose streams from {} (written by {})", transforms, streams,
             durable_.path(), s->server_id());
}

core::Status Server::Impl::SetAccepted(const core::SetRequest& set) {
  durable_.RecordSet(set);
  return durable_.Flush();
}

core::Status Server::Impl::StreamCreated(const core::CreateStreamOp& op) {
  durable_.RecordStreamCreated(op);
  return durable_.Flush();
}

core::Status Server::Impl::StreamDeleted(const core::DeleteStreamOp& op) {
  durable_.RecordStreamDeleted(op.name);
  return durable_.Flush();
}

// ---- pose streams --------------------------------------------------------------------------
void Server::Impl::Publish(const core::PoseStreamSample& sample) {
  const framegraph_wire_PoseSample wire = transport::ToWire(sample);
  const dds_return_t rc = dds_write(pose_writer_.get(), &wire);
  if (rc < 0) log_->warn("pose stream '{}': dds_write failed: {}", sample.stream, dds_strretcode(rc));
}

void Server::Impl::End(const std::string& stream) {
  // The stream's instance goes too, so subscribers see it end.
  const framegraph_wire_PoseSample key = transport::PoseStreamKey(stream);
  dds_unregister_instance(pose_writer_.get(), &key);
}

// ---- stats, expiry -------------------------------------------------------------------------
core::StatsSnapshot Server::Impl::Snapshot() {
  LiveNumbers live;
  live.server_id = server_id_;
  live.frames = graph_.Frames().size();
  if (ingest_) {
    live.transforms_total = ingest_->transforms();
    live.dropped_samples = ingest_->drops().total();
  }
  live.pose_streams = streams_.size();
  live.pose_failures = streams_.failures();
  if (channel_) {
    const transport::ServerChannel::Counters c = channel_->counters();
    live.parked_requests = c.parked_replies + c.unverified;
    live.clients = c.clients;
    live.refused_requests = c.refused_requests;
    live.dropped_replies = c.dropped_replies;
    live.reply_writers = c.reply_writers;
  }
  live.pending_waits = dispatcher_.pending_waits();
  return stats_.Snapshot(live);
}

void Server::Impl::PublishStats() {
  const auto now = Clock::now();
  stats_.Roll(now, ingest_ ? ingest_->transforms() : 0);
  const core::StatsSnapshot s = Snapshot();
  const framegraph_wire_Stats wire = transport::ToWire(s);
  const dds_return_t rc = dds_write(stats_writer_.get(), &wire);
  if (rc < 0) log_->warn("stats: dds_write failed: {}", dds_strretcode(rc));
  // A burst of queued work (big batches) leaves freed memory in malloc's arenas; once the queues
  // are empty, give it back to the system so the server's size follows its load.
  if (work_.queued_ops() == 0) ::malloc_trim(0);
  scheduler_.At(now + limits_.stats_period, [this] { PublishStats(); });
}

void Server::Impl::ExpireFrames() {
  // Silence in arrival (steady) time, the graph's default arrival clock: not sample stamps.
  const std::size_t removed = graph_.RemoveStaleFrames(std::chrono::steady_clock::now(), limits_.frame_expiry);
  if (removed > 0) log_->debug("expired {} frames", removed);
  scheduler_.At(Clock::now() + std::chrono::seconds(1), [this] { ExpireFrames(); });
}

// ---------------------------------------------------------------------------------------------
Server::Server(const config::ServerConfig& config, Loggers loggers)
    : impl_(std::make_unique<Impl>(config, std::move(loggers))) {}
Server::~Server() = default;
void Server::Stop() { impl_->Stop(); }

}  // namespace framegraph::server
