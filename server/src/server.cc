// framegraphd's wiring: which object does what, on which thread. The logic lives in the parts:
// dispatcher.cc (what each op means), ingest.cc (transforms in), pose_streams.cc, stats.cc,
// metrics.cc (Prometheus), scheduler.cc (timers), work_queue.cc (fair queued work), http_server.cc
// and status_page.cc (the HTTP endpoint), and transport's server_channel.cc (requests in, replies
// out, client state).
#include "framegraph/server/server.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <thread>

#include "framegraph.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/server/authorization.h"
#include "framegraph/server/dispatcher.h"
#include "framegraph/server/graphviz.h"
#include "framegraph/server/health.h"
#include "framegraph/server/http_server.h"
#include "framegraph/server/ingest.h"
#include "framegraph/server/limits.h"
#include "framegraph/server/metrics.h"
#include "framegraph/server/pose_streams.h"
#include "framegraph/server/replication.h"
#include "framegraph/server/scheduler.h"
#include "framegraph/server/shared_memory.h"
#include "framegraph/server/snapshot.h"
#include "framegraph/server/stats.h"
#include "framegraph/server/catch_up.h"
#include "framegraph/server/stream_replication.h"
#include "framegraph/server/status_page.h"
#include "framegraph/server/work_queue.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/server_channel.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::server {
namespace {

using Clock = std::chrono::steady_clock;

/// How long an accepted set waits for the other replicas (and any subscriber) to acknowledge it
/// before the client is answered (Replication). Below the client's default timeout (2 s) with room
/// for a failover.
constexpr std::chrono::milliseconds kReplicationAckTimeout{500};
/// How often a starting replica checks whether it has caught up (CatchUp).
constexpr std::chrono::milliseconds kCatchUpPoll{5};

transport::Guid128 ToGuid(const ClientId& c) { return transport::Guid128{c.hi, c.lo}; }
ClientId ToClient(const transport::Guid128& g) { return ClientId{g.hi, g.lo}; }

core::FrameGraphOptions GraphOptions(const ServerLimits& limits, SharedMemoryGraph* shm) {
  core::FrameGraphOptions o;
  o.segment = shm == nullptr ? nullptr : shm->writer();
  o.cache_time = limits.cache_time;
  o.max_frames = limits.max_frames;
  o.max_frame_name_bytes = limits.max_frame_name_bytes;
  return o;
}

/// Whether a single op is answered on the receive thread (cheap and bounded) or queued for a
/// worker: its reply can be large (every frame, the whole tree as text), or it waits: a set for
/// the other replicas' acknowledgements (Replication) and, with a snapshot, for a disk write, a
/// stream change for the disk write. Neither may hold the receive thread.
bool AnsweredInline(const core::ServiceOp& op, bool /*durable*/) {
  if (std::holds_alternative<core::GraphOp>(op)) return false;
  // A stream change waits for the other replicas (StreamReplication), and with a snapshot for the
  // disk.
  if (std::holds_alternative<core::CreateStreamOp>(op) || std::holds_alternative<core::DeleteStreamOp>(op)) {
    return false;
  }
  const auto* request = std::get_if<core::Request>(&op);
  if (request == nullptr) return true;
  if (std::holds_alternative<core::SetRequest>(*request)) return false;
  return !std::holds_alternative<core::FramesRequest>(*request);
}

/// The HTTP endpoint's address (config http.listen or --http), parsed before anything starts.
std::optional<ListenAddress> HttpAddress(const config::ServerConfig& cfg) {
  if (cfg.http().listen().empty()) return std::nullopt;
  return ParseListenAddress(cfg.http().listen(), "http listen address (--http or config http.listen)");
}

DotOptions DotOptionsFrom(const config::ServerConfig& cfg) {
  DotOptions o;
  if (!cfg.http().graphviz_dot().empty()) o.command = cfg.http().graphviz_dot();
  return o;
}

const OpKind kWaitOp = OpKindOf(core::ServiceOp(core::WaitOp{}));
/// A thread silent for longer than this makes /healthz fail. The scheduler beats every second;
/// its callbacks are short, so ten seconds of silence means it is stuck, not busy.
constexpr auto kMaxThreadSilence = std::chrono::seconds(10);
constexpr std::size_t kMaxListedFrames = 5000;
constexpr std::size_t kDefaultDrawnFrames = 300;

HttpResponse Text(int status, std::string body) { return HttpResponse{status, "text/plain; charset=utf-8", std::move(body)}; }

}  // namespace

class Server::Impl final : public Responder, public StatsSource, public PoseSink, public AcceptedChanges {
 public:
  Impl(const config::ServerConfig& cfg, Loggers loggers, Identity identity);
  ~Impl() override { Stop(); }
  void Stop();

  // Responder: every answer, inline, queued or deferred, leaves through here (and Send).
  void Respond(const RequestContext& request, std::vector<core::ServiceResult> results) override {
    Send(request, std::move(results), {});
  }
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
  /// Caps the reply's size, counts its results (op kind i: kinds[i], or request.op_kind for all
  /// when `kinds` is empty) and sends it.
  void Send(const RequestContext& request, std::vector<core::ServiceResult> results, std::span<const OpKind> kinds);
  void OnRequest(transport::IncomingRequest&& request);
  /// Logs an error if the server's own GUID does not carry its subject's hash.
  void CheckOwnSubject(const std::string& own_subject) const;
  /// Ingest thread: another replica's accepted set, now in the graph.
  void OnReplicatedSet(const core::SetRequest& set);
  /// Scheduler thread: a pose stream's definition from another replica (or our own echo).
  void ApplyReplicatedStream(const StreamReplication::Change& change);
  void OnClientGone(const transport::Guid128& client);
  /// Queues `ops` (one request) for the workers; answers "server busy" when the caps say no.
  void Queue(const RequestContext& ctx, std::vector<core::Result<core::ServiceOp>> ops);
  void PublishStats();
  /// Keeps this replica the owner of its pose streams while it runs (transport::kPoseLivelinessLease).
  void AssertPoseLiveliness();
  void ExpireFrames();
  /// Blocks until this replica may serve (catch_up.h): it has what the serving replicas have and
  /// reaches every replica, or no serving replica was found within the discovery window, or the
  /// catch-up window (limits_.catch_up) has passed.
  void CatchUp();
  void BeatSharedMemory();
  /// The snapshot's transforms and pose streams back into the graph (before anything can ask).
  void Restore();
  /// The numbers of every part, as /metrics, the stats op and the status page report them.
  /// Thread-safe; the DDS parts (channel, ingest) only once ready_. Frames are counted only when
  /// asked (FrameGraph::Frames() copies every frame under the graph's writer lock).
  MetricsGauges Gauges(bool count_frames) const;
  // The HTTP endpoint (civetweb's threads): read-only, thread-safe state only.
  void StartHttp();
  void SchedulerBeat();
  HttpResponse Healthz() const;
  HttpResponse Readyz() const;
  HttpResponse Metrics() const;
  HttpResponse StatusJsonResponse() const;
  HttpResponse GraphSvg();

  const config::ServerConfig cfg_;
  const ServerLimits limits_;
  const std::optional<ListenAddress> http_address_;  // a bad one stops start-up before DDS starts
  std::shared_ptr<spdlog::logger> log_;
  // Before the graph, which mirrors into it.
  std::unique_ptr<SharedMemoryGraph> shm_;
  core::FrameGraph graph_;
  StatsCollector stats_;
  RequestMetrics metrics_;
  Heartbeat scheduler_beat_;
  SvgRenderer svg_;
  std::atomic<bool> stopped_{false};
  /// Set (release) once the config's statics are in and the channel and ingest exist; the HTTP
  /// handlers touch channel_ and ingest_ only after reading it true (acquire).
  std::atomic<bool> ready_{false};

  // DDS and threads last: they call into everything above. Stop() tears them down first.
  transport::Participant participant_;
  std::string server_id_;
  // Before the channel: its subjects point into this.
  const Authorization authorization_;
  DurableState durable_;
  Replication replication_;
  transport::Entity pose_topic_;
  transport::Entity pose_writer_;
  transport::Entity stats_topic_;
  transport::Entity stats_writer_;
  Scheduler scheduler_;
  PoseStreams streams_;
  // After the streams and the scheduler it posts to; before the dispatcher that calls it.
  StreamReplication stream_replication_;
  Dispatcher dispatcher_;
  WorkQueue work_;
  ClientShares shares_;
  std::unique_ptr<transport::ServerChannel> channel_;
  std::unique_ptr<Ingest> ingest_;
  // Last: its handlers read everything above, so it is destroyed (and stopped) first, also when
  // the constructor throws.
  std::unique_ptr<HttpServer> http_;
};

Server::Impl::Impl(const config::ServerConfig& cfg, Loggers loggers, Identity identity)
    : cfg_(cfg),
      limits_(LimitsFrom(cfg)),
      http_address_(HttpAddress(cfg)),
      log_(loggers.server ? loggers.server : std::make_shared<spdlog::logger>("framegraph.server")),
      shm_(SharedMemoryGraph::Create(cfg, limits_, *log_)),
      graph_(GraphOptions(limits_, shm_.get())),
      svg_(DotOptionsFrom(cfg)),
      participant_(static_cast<dds_domainid_t>(cfg.domain_id()), cfg.cyclone_config_file()),
      server_id_(transport::ToString(transport::EntityGuid(participant_.get()))),
      authorization_(cfg.authorization(), transport::IsSecureGuid(transport::EntityGuid(participant_.get())),
                     identity.subject),
      durable_(cfg.snapshot_path(), server_id_, log_),
      replication_(participant_.get(), server_id_, kReplicationAckTimeout, log_),
      scheduler_(log_),
      streams_(graph_, *this, scheduler_, limits_.max_pose_streams, /*publishing=*/false),
      stream_replication_(participant_.get(), kReplicationAckTimeout,
                          [this](StreamReplication::Change c) {
                            // Cyclone's listener thread: only enqueue (a write on this topic
                            // from its own reader's listener would wait for itself).
                            scheduler_.At(Clock::now(), [this, c = std::move(c)] { ApplyReplicatedStream(c); });
                          },
                          log_),
      dispatcher_(graph_, streams_, *this, scheduler_, *this, limits_.dispatch, {}, this),
      work_(limits_.work, log_) {
  // HTTP first, so /healthz answers (and /readyz says "starting") while the rest comes up.
  if (http_address_) StartHttp();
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
  // Every replica publishes every stream; readers take the strongest live writer's samples. The
  // strength comes from the server id (its GUID), so two replicas practically never tie.
  pose_writer_ = transport::Entity(
      dds_create_writer(participant_.get(), pose_topic_.get(),
                        transport::PoseWriterQos(transport::PoseWriterStrength(server_id_)).get(),
                        nullptr),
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

  if (authorization_.enforced()) CheckOwnSubject(identity.subject);
  log_->info("{}", authorization_.Describe());
  // Ingest first, then the catch-up, then the request channel: until its request reader exists no
  // client can discover this replica (catch_up.h), so it answers nothing before it has caught up.
  Ingest::Options ingest_options;
  ingest_options.ros2 = !cfg_.has_ros2_interop() || cfg_.ros2_interop();
  ingest_options.future_stamp_tolerance = limits_.dispatch.future_stamp_tolerance;
  ingest_options.own_authority = replication_.authority();
  ingest_ = std::make_unique<Ingest>(
      participant_.get(), graph_, ingest_options, [this] { streams_.GraphChanged(); }, log_,
      [this](const core::SetRequest& set) { OnReplicatedSet(set); });
  CatchUp();

  transport::ServerChannel::Options channel_options = limits_.channel;
  channel_options.subjects = authorization_.subjects();
  channel_ = std::make_unique<transport::ServerChannel>(
      participant_.get(), channel_options, [this](transport::IncomingRequest&& r) { OnRequest(std::move(r)); },
      [this](const transport::Guid128& client) { OnClientGone(client); });

  scheduler_.At(Clock::now() + limits_.stats_period, [this] { PublishStats(); });
  if (shm_) scheduler_.At(Clock::now() + SharedMemoryGraph::kBeatPeriod, [this] { BeatSharedMemory(); });
  AssertPoseLiveliness();
  if (limits_.frame_expiry > core::Duration::zero()) {
    scheduler_.At(Clock::now() + std::chrono::seconds(1), [this] { ExpireFrames(); });
  }
  if (shm_) shm_->Serve();  // only now: same-host clients read no replica that is catching up
  streams_.StartPublishing();  // nor do subscribers get poses from one (PoseStreams' constructor)
  ready_.store(true, std::memory_order_release);
  log_->info("framegraphd {} serving on domain {} ({} static transforms, {} pose streams, ROS 2 interop {}{})",
             server_id_, cfg_.domain_id(), cfg_.static_transforms_size(), cfg_.pose_streams_size(),
             ingest_options.ros2 ? "on" : "off",
             http_address_ ? ", HTTP on http://" + http_address_->ToString() + "/" : std::string());
}

void Server::Impl::CatchUp() {
  const auto start = Clock::now();
  std::optional<PeerWatch> watch;
  try {
    watch.emplace(participant_.get());
  } catch (const std::exception& e) {
    // E.g. DDS Security permissions made before readiness existed (the server role may not read
    // framegraph/reply and framegraph/stats): serve after the discovery window, as a lone replica.
    log_->warn("catching up with the other replicas is not possible ({}): serving after {} ms without it", e.what(),
               limits_.catch_up.discovery.count());
    std::this_thread::sleep_for(std::min(limits_.catch_up.discovery, limits_.catch_up.max_wait));
    return;
  }
  std::vector<PeerState> peers;
  CatchUpVerdict verdict = CatchUpVerdict::kWait;
  for (;;) {
    try {
      peers = watch->Peers();
    } catch (const std::exception& e) {
      log_->warn("catching up with the other replicas: {}; serving without it", e.what());
      return;
    }
    const std::vector<std::string> reached = replication_.ReachedParticipants();
    for (PeerState& p : peers) {
      p.reached = std::find(reached.begin(), reached.end(), p.server_id) != reached.end();
      if (p.frames) {
        p.missing = static_cast<std::size_t>(std::count_if(p.frames->begin(), p.frames->end(), [this](const std::string& f) {
          return !graph_.FindFrame(f).has_value();
        }));
      }
    }
    verdict = DecideCatchUp(Clock::now() - start, peers, limits_.catch_up);
    if (verdict != CatchUpVerdict::kWait) break;
    std::this_thread::sleep_for(kCatchUpPoll);
  }
  const std::size_t frames = graph_.Frames().size();
  const auto serving = std::count_if(peers.begin(), peers.end(), [](const PeerState& p) { return p.serving; });
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (verdict == CatchUpVerdict::kGaveUp && !peers.empty()) {
    log_->warn("serving after {:.0f} ms without having caught up ({} frames here; {} other replicas, {} serving, "
               "not all reached or ahead)", ms, frames, peers.size(), serving);
  } else {
    log_->info("ready after {:.0f} ms: {} ({} frames; {} other replicas, {} serving)", ms, ToString(verdict), frames,
               peers.size(), serving);
  }
}

void Server::Impl::Stop() {
  if (stopped_.exchange(true)) return;
  ready_.store(false);
  // Clients on this host go to DDS from their next call (and find the next server's segment).
  if (shm_) shm_->Close();
  // HTTP first: once it has stopped no handler runs, so the parts it reads may go.
  http_.reset();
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
void Server::Impl::CheckOwnSubject(const std::string& own_subject) const {
  // The recognition of subjects rests on Cyclone deriving a secure participant's GUID from its
  // certificate's subject (transport/authenticated_subject.h). Our own participant shows whether
  // that holds here: if not, no requester would ever be recognised, and every mutation refused.
  if (own_subject.empty()) {
    log_->warn("DDS Security on, but the server's own subject is unknown: its authorization cannot be checked");
    return;
  }
  const core::Result<transport::SubjectPrefix> prefix = transport::SubjectGuidPrefix(own_subject);
  if (!prefix) {
    log_->warn("DDS Security on, but the server's own subject cannot be encoded to check its authorization: {}",
               prefix.error().message);
    return;
  }
  const transport::SubjectDirectory own({own_subject});
  if (own.Find(transport::EntityGuid(participant_.get())) == nullptr) {
    log_->error("DDS Security on, but the server's GUID {} does not carry the hash of its subject {}: requesters' "
                "subjects cannot be recognised, so every set and pose stream change will be refused",
                server_id_, own_subject);
  }
}

void Server::Impl::OnRequest(transport::IncomingRequest&& request) {
  RequestContext ctx{ToClient(request.client), request.seq, request.received, kUnknownOp};
  ctx.subject = request.subject;
  ctx.may_mutate = authorization_.MayMutate(request.subject);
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
    ctx.op_kind = OpKindOf(*op);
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
    std::vector<OpKind> kinds;  // a batch's, op by op, for the metrics
  };
  std::vector<OpKind> kinds;
  if (n > 1) {
    kinds.reserve(n);
    for (const auto& op : ops) kinds.push_back(op ? OpKindOf(*op) : kUnknownOp);
  }
  auto job = std::make_shared<Job>(Job{ctx, std::move(ops), {}, std::move(kinds)});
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
    while (job->results.size() < end) {
      job->results.push_back(dispatcher_.DispatchInBatch(job->ops[job->results.size()], job->ctx));
    }
    const std::size_t left = job->ops.size() - job->results.size();
    if (left == 0) Send(job->ctx, std::move(job->results), job->kinds);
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
  Send(ctx, std::move(busy), job->kinds);
}

void Server::Impl::Send(const RequestContext& request, std::vector<core::ServiceResult> results,
                        std::span<const OpKind> kinds) {
  // The reply size cap: results past it become errors that say so, in place, so a batch keeps
  // one result per op and the client learns what to split. Errors do not count: a reply always
  // carries one result per op, and an error's size is bounded by its text (names are capped).
  std::size_t bytes = 0;
  for (std::size_t i = 0; i < results.size(); ++i) {
    core::ServiceResult& r = results[i];
    if (!core::IsError(r)) bytes += transport::WireSize(r);
    if (bytes > limits_.max_reply_bytes) {
      r = core::Reply(core::InvalidArgument("reply of more than " + std::to_string(limits_.max_reply_bytes) +
                                            " bytes (maxReplyBytes): ask for less, or split the batch"));
    }
    // Counted as sent, after the cap: what the client gets.
    metrics_.CountResult(i < kinds.size() ? kinds[i] : request.op_kind, r);
  }
  transport::ServerChannel* channel = channel_.get();
  if (channel == nullptr) return;
  channel->Reply(ToGuid(request.client), request.seq, std::move(results));
  const auto elapsed = Clock::now() - request.received;
  stats_.latency.Record(elapsed);
  // A wait's time is the wait its client asked for, not the server's handling time.
  if (request.op_kind != kWaitOp) metrics_.RecordDuration(elapsed);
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
    if (set.is_static) replication_.Adopt(set, "");  // republished for the other replicas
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
  // On disk (if configured), then at the other replicas, then acknowledged: an acknowledged set
  // survives kill -9 of this replica through either (docs/reliability.md).
  durable_.RecordSet(set);
  if (core::Status s = durable_.Flush(); !s) return s;
  return replication_.Publish(set);
}

void Server::Impl::OnReplicatedSet(const core::SetRequest& set) {
  // Kept like a set of our own: in the snapshot and, for a static, in the statics this replica
  // republishes for late joiners. Both on the scheduler thread, never here: this is Cyclone's
  // thread inside the tf_static reader's listener, and a write on tf_static from it would be
  // delivered to that same reader, whose listener Cyclone does not run twice at once (the thread
  // waits for itself: a deadlock).
  durable_.RecordSet(set);
  scheduler_.At(Clock::now(), [this, set] {
    if (durable_.durable()) {
      if (core::Status s = durable_.Flush(); !s) log_->warn("snapshot: {}", s.error().message);
    }
    replication_.Adopt(set, set.authority);
  });
}

core::Status Server::Impl::StreamCreated(const core::CreateStreamOp& op) {
  // On disk (if configured), then at the other replicas, then acknowledged (worker thread).
  durable_.RecordStreamCreated(op);
  if (core::Status s = durable_.Flush(); !s) return s;
  return stream_replication_.AcceptedCreate(op);
}

core::Status Server::Impl::StreamDeleted(const core::DeleteStreamOp& op) {
  durable_.RecordStreamDeleted(op.name);
  if (core::Status s = durable_.Flush(); !s) return s;
  return stream_replication_.AcceptedDelete(op.name);
}

void Server::Impl::ApplyReplicatedStream(const StreamReplication::Change& change) {
  if (stopped_.load() || !stream_replication_.Adopt(change)) return;
  // A newer definition replaces whatever this replica has under the name.
  const bool had = streams_.Delete(core::DeleteStreamOp{change.op.name}).ok();
  if (change.deleted) {
    if (had) durable_.RecordStreamDeleted(change.op.name);
  } else if (core::Status s = streams_.Create(change.op); !s) {
    log_->warn("replicated pose stream '{}' not created: {}", change.op.name, s.error().message);
    if (had) durable_.RecordStreamDeleted(change.op.name);
  } else {
    durable_.RecordStreamCreated(change.op);
  }
  if (durable_.durable()) {
    if (core::Status s = durable_.Flush(); !s) log_->warn("snapshot: {}", s.error().message);
  }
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
MetricsGauges Server::Impl::Gauges(bool count_frames) const {
  MetricsGauges g;
  g.server_id = server_id_;
  g.domain = cfg_.domain_id();
  if (count_frames) g.frames = graph_.Frames().size();
  g.pose_streams = streams_.size();
  g.pose_samples = streams_.published();
  g.pose_failures = streams_.failures();
  g.pending_waits = dispatcher_.pending_waits();
  g.queued_ops = work_.queued_ops();
  g.requests_received = stats_.requests.requests.load(std::memory_order_relaxed);
  g.requests_busy = stats_.requests.busy.load(std::memory_order_relaxed);
  if (shm_) {
    g.shm_bytes = shm_->bytes();
    g.shm_frames_refused = shm_->frames_refused();
    g.shm_history_truncations = shm_->history_truncations();
  }
  if (ready_.load(std::memory_order_acquire)) {
    g.transforms_ingested = ingest_->transforms();
    g.dropped_invalid = ingest_->drops().invalid.load(std::memory_order_relaxed);
    g.dropped_future = ingest_->drops().future.load(std::memory_order_relaxed);
    g.dropped_oversize = ingest_->drops().oversize.load(std::memory_order_relaxed);
    const transport::ServerChannel::Counters c = channel_->counters();
    g.clients = c.clients;
    g.parked_replies = c.parked_replies;
    g.unverified_requests = c.unverified;
    g.requests_refused_by_channel = c.refused_requests;
    g.replies_dropped = c.dropped_replies;
    g.reply_writers = c.reply_writers;
  }
  return g;
}

core::StatsSnapshot Server::Impl::Snapshot() {
  const MetricsGauges g = Gauges(true);
  LiveNumbers live;
  live.server_id = g.server_id;
  live.frames = g.frames;
  live.transforms_total = g.transforms_ingested;
  live.dropped_samples = g.dropped_invalid + g.dropped_future + g.dropped_oversize;
  live.pose_streams = g.pose_streams;
  live.pose_failures = g.pose_failures;
  live.parked_requests = g.parked_replies + g.unverified_requests;
  live.clients = g.clients;
  live.refused_requests = g.requests_refused_by_channel;
  live.dropped_replies = g.replies_dropped;
  live.pending_waits = g.pending_waits;
  live.reply_writers = g.reply_writers;
  live.errors = metrics_.errors();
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

void Server::Impl::AssertPoseLiveliness() {
  const dds_return_t rc = dds_assert_liveliness(pose_writer_.get());
  if (rc < 0) log_->warn("pose streams: dds_assert_liveliness: {}", dds_strretcode(rc));
  scheduler_.At(Clock::now() + std::chrono::nanoseconds(transport::kPoseLivelinessAssert), [this] { AssertPoseLiveliness(); });
}

void Server::Impl::BeatSharedMemory() {
  shm_->Beat(*log_);
  scheduler_.At(Clock::now() + SharedMemoryGraph::kBeatPeriod, [this] { BeatSharedMemory(); });
}

void Server::Impl::ExpireFrames() {
  // Silence in arrival (steady) time, the graph's default arrival clock: not sample stamps.
  const std::size_t removed = graph_.RemoveStaleFrames(std::chrono::steady_clock::now(), limits_.frame_expiry);
  if (removed > 0) log_->debug("expired {} frames", removed);
  scheduler_.At(Clock::now() + std::chrono::seconds(1), [this] { ExpireFrames(); });
}

// ---- HTTP: metrics, health, status page (civetweb's threads) -------------------------------
void Server::Impl::StartHttp() {
  SchedulerBeat();
  std::map<std::string, HttpServer::Handler> routes;
  routes["/metrics"] = [this] { return Metrics(); };
  routes["/healthz"] = [this] { return Healthz(); };
  routes["/readyz"] = [this] { return Readyz(); };
  routes["/"] = [] { return HttpResponse{200, "text/html; charset=utf-8", std::string(StatusPageHtml())}; };
  routes["/status.json"] = [this] { return StatusJsonResponse(); };
  routes["/graph.svg"] = [this] { return GraphSvg(); };
  HttpServer::Options options;
  options.address = *http_address_;
  http_ = std::make_unique<HttpServer>(options, std::move(routes), log_);
}

void Server::Impl::SchedulerBeat() {
  scheduler_beat_.Beat();
  scheduler_.At(Clock::now() + std::chrono::seconds(1), [this] { SchedulerBeat(); });
}

HttpResponse Server::Impl::Healthz() const {
  std::vector<ThreadBeat> beats = {{"scheduler", scheduler_beat_.last()}};
  if (ready_.load(std::memory_order_acquire)) beats.push_back({"reply channel", channel_->owner_heartbeat()});
  const HealthReport report = JudgeHealth(beats, Clock::now(), kMaxThreadSilence);
  return Text(report.healthy ? 200 : 503, report.text);
}

HttpResponse Server::Impl::Readyz() const {
  if (!ready_.load(std::memory_order_acquire)) {
    return Text(503, stopped_.load() ? "not ready: stopping\n"
                                     : "not ready: starting (config statics, ingest, catching up with the other replicas, "
                                       "DDS request channel)\n");
  }
  const HealthReport health = JudgeHealth({{"scheduler", scheduler_beat_.last()},
                                           {"reply channel", channel_->owner_heartbeat()}},
                                          Clock::now(), kMaxThreadSilence);
  if (!health.healthy) return Text(503, "not ready: " + health.text);
  return Text(200, "ready: server " + server_id_ + " on DDS domain " + std::to_string(cfg_.domain_id()) + ", " +
                       std::to_string(cfg_.static_transforms_size()) + " static transforms from the config\n");
}

HttpResponse Server::Impl::Metrics() const {
  return HttpResponse{200, std::string(kPrometheusContentType), PrometheusText(metrics_, Gauges(true))};
}

HttpResponse Server::Impl::StatusJsonResponse() const {
  const std::vector<StatusFrame> ordered = TreeOrder(graph_.Frames());
  const std::size_t max_drawn = cfg_.http().has_max_drawn_frames() ? cfg_.http().max_drawn_frames() : kDefaultDrawnFrames;
  const MetricsGauges g = Gauges(false);
  LiveNumbers live;
  live.server_id = g.server_id;
  live.clients = g.clients;
  const core::StatsSnapshot stats = stats_.Snapshot(live);
  StatusHeader header;
  header.server_id = server_id_;
  header.domain = cfg_.domain_id();
  header.clients = g.clients;
  header.requests_total = stats.requests_total;
  header.requests_per_s = stats.requests_per_s;
  header.transforms_per_s = stats.transforms_per_s;
  const core::TimePoint now = std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
  return HttpResponse{200, "application/json",
                      StatusJson(header, ordered, now, kMaxListedFrames,
                                 GraphVersion(StatusDot(ordered, max_drawn)), max_drawn)};
}

HttpResponse Server::Impl::GraphSvg() {
  const std::vector<StatusFrame> ordered = TreeOrder(graph_.Frames());
  const std::size_t max_drawn = cfg_.http().has_max_drawn_frames() ? cfg_.http().max_drawn_frames() : kDefaultDrawnFrames;
  SvgOrError svg = svg_.Render(StatusDot(ordered, max_drawn));
  if (auto* text = std::get_if<std::string>(&svg)) return HttpResponse{200, "image/svg+xml", std::move(*text)};
  const RenderError& e = std::get<RenderError>(svg);
  const int status = e.kind == RenderError::Kind::kUnavailable ? 503 : e.kind == RenderError::Kind::kTimeout ? 504 : 500;
  return Text(status, e.message + "\n");
}

// ---------------------------------------------------------------------------------------------
Server::Server(const config::ServerConfig& config, Loggers loggers, Identity identity)
    : impl_(std::make_unique<Impl>(config, std::move(loggers), std::move(identity))) {}
Server::~Server() = default;
void Server::Stop() { impl_->Stop(); }

}  // namespace framegraph::server
