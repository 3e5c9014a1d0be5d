#include "framegraph/server/server.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <queue>
#include <thread>
#include <vector>

#include "framegraph.h"
#include "ros2_tf.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/server/stats.h"
#include "framegraph/transport/channel.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::server {
namespace {

using Clock = std::chrono::steady_clock;
using transport::Entity;
using transport::Guid128;
using transport::ResultKind;
using transport::ServiceOp;
using transport::ServiceResult;

/// Bound on queued batches waiting for a worker; beyond it a batch is refused (INVALID_ARGUMENT
/// "server busy") rather than growing memory without limit.
constexpr std::size_t kMaxQueuedBatches = 10000;

ServiceResult ErrorResult(core::Error e, ResultKind kind = ResultKind::kCore) {
  ServiceResult r;
  r.kind = kind;
  r.reply = std::move(e);
  return r;
}

ServiceResult OkResult(ResultKind kind) {
  ServiceResult r;
  r.kind = kind;
  r.reply = core::SetReply{};
  return r;
}

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// A timer queue on one thread: Schedule(at, fn) runs fn at `at` on the scheduler thread.
/// Callbacks must be short (they delay each other).
class Scheduler {
 public:
  explicit Scheduler(std::shared_ptr<spdlog::logger> log) : log_(std::move(log)), thread_([this] { Run(); }) {}
  ~Scheduler() { Stop(); }
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  void Schedule(Clock::time_point at, std::function<void()> fn) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
      queue_.push(Item{at, next_id_++, std::move(fn)});
    }
    cv_.notify_one();
  }
  void Stop() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    cv_.notify_one();
    if (thread_.joinable()) thread_.join();
  }

 private:
  struct Item {
    Clock::time_point at;
    std::uint64_t id;
    std::function<void()> fn;
    bool operator>(const Item& o) const { return at != o.at ? at > o.at : id > o.id; }
  };
  void Run() {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
      if (queue_.empty()) {
        cv_.wait(lock);
        continue;
      }
      // A copy: wait_until reads its deadline again after waking, and a Schedule meanwhile may
      // have reallocated the queue under a reference to top() (AddressSanitizer caught it).
      const Clock::time_point next_at = queue_.top().at;
      if (next_at > Clock::now()) {
        cv_.wait_until(lock, next_at);
        continue;
      }
      Item item = queue_.top();
      queue_.pop();
      lock.unlock();
      try {
        item.fn();
      } catch (const std::exception& e) {
        log_->error("scheduled task failed: {}", e.what());
      } catch (...) {
        log_->error("scheduled task failed: unknown exception");
      }
      lock.lock();
    }
  }

  std::shared_ptr<spdlog::logger> log_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue_;
  std::uint64_t next_id_ = 0;
  bool stopping_ = false;
  std::thread thread_;  // last: starts after the members it uses exist
};

/// A fixed pool of worker threads for batches.
class WorkerPool {
 public:
  WorkerPool(std::size_t threads, std::shared_ptr<spdlog::logger> log) : log_(std::move(log)) {
    for (std::size_t i = 0; i < std::max<std::size_t>(threads, 1); ++i) threads_.emplace_back([this] { Run(); });
  }
  ~WorkerPool() { Stop(); }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  bool Post(std::function<void()> fn) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_ || queue_.size() >= kMaxQueuedBatches) return false;
      queue_.push_back(std::move(fn));
    }
    cv_.notify_one();
    return true;
  }
  void Stop() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    cv_.notify_all();
    for (auto& t : threads_) {
      if (t.joinable()) t.join();
    }
  }

 private:
  void Run() {
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock lock(mutex_);
        cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
        if (stopping_) return;
        fn = std::move(queue_.front());
        queue_.pop_front();
      }
      try {
        fn();
      } catch (const std::exception& e) {
        log_->error("batch failed: {}", e.what());
      } catch (...) {
        log_->error("batch failed: unknown exception");
      }
    }
  }

  std::shared_ptr<spdlog::logger> log_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace

class Server::Impl {
 public:
  Impl(const config::ServerConfig& cfg, Loggers loggers);
  ~Impl() { Stop(); }
  void Stop();

 private:
  struct Stream {
    std::string name;
    std::string target;
    std::string source;
    double rate_hz = 0;
    std::mutex mutex;  // guards the fields below (a tick and an on-change evaluation may race)
    bool has_last = false;
    core::TimePoint last_stamp{};
    bool last_failed = false;
    std::uint64_t seq = 0;
    bool deleted = false;
  };
  struct WaitState {
    Guid128 client;
    std::uint64_t seq = 0;
    Clock::time_point t0;
    core::TransformQuery query;
    core::Duration timeout{};
    std::atomic<bool> done{false};
    std::atomic<std::uint64_t> handle{0};
  };
  struct IngestReader {
    Impl* impl = nullptr;
    bool is_static = false;
    bool ros = false;
    std::string topic_name;
    Entity topic;
    Entity reader;
  };

  void OnRequest(const framegraph_wire_Request& request);
  void RunBatch(const Guid128& client, std::uint64_t seq, Clock::time_point t0,
                std::vector<core::Result<ServiceOp>> ops);
  /// Runs one op; returns nullopt when the answer comes later (wait_for_transform).
  std::optional<ServiceResult> RunOp(ServiceOp& op, const Guid128& client, std::uint64_t seq, Clock::time_point t0);
  void Respond(const Guid128& client, std::uint64_t seq, std::vector<ServiceResult> results, Clock::time_point t0);

  void StartWait(transport::WaitOp op, const Guid128& client, std::uint64_t seq, Clock::time_point t0);
  void FinishWait(const std::shared_ptr<WaitState>& w, core::Transformability outcome);

  core::Status AddStream(const std::string& name, const std::string& target, const std::string& source, double rate_hz);
  core::Status RemoveStream(const std::string& name);
  void ScheduleStreamTick(const std::shared_ptr<Stream>& s, Clock::time_point at);
  /// Looks the stream's pose up and publishes it if it is new. `on_change` evaluations count a
  /// failure only when the previous one succeeded (they run after every ingested sample).
  void EvaluateStream(Stream& s, bool on_change);
  void EvaluateOnChangeStreams();
  /// After graph data changed: on-change pose streams look again.
  void AfterSet() {
    if (on_change_streams_.load(std::memory_order_relaxed) > 0) EvaluateOnChangeStreams();
  }

  void AddIngestReader(const char* topic, bool is_static, bool ros);
  static void OnIngestData(dds_entity_t reader, void* arg);
  void Ingest(const core::SetRequest& set);

  std::string GraphText() const;
  transport::StatsSnapshot CurrentStats();
  void PublishStats();
  void ExpireFrames();
  void RetryParked() {
    if (channel_) channel_->RetryParked();
    scheduler_->Schedule(Clock::now() + std::chrono::milliseconds(5), [this] { RetryParked(); });
  }

  config::ServerConfig cfg_;
  std::shared_ptr<spdlog::logger> log_;
  core::FrameGraph graph_;
  ServerCounters counters_;
  LatencyHistogram latency_;

  std::mutex streams_mutex_;
  std::map<std::string, std::shared_ptr<Stream>> streams_;
  std::atomic<int> on_change_streams_{0};

  std::mutex waits_mutex_;
  std::map<std::uint64_t, std::shared_ptr<WaitState>> waits_;  // by a local id, for shutdown
  std::uint64_t next_wait_id_ = 1;

  std::mutex stats_mutex_;
  transport::StatsSnapshot last_stats_;
  Clock::time_point last_stats_time_ = Clock::now();
  std::uint64_t last_transforms_ = 0;
  std::uint64_t last_requests_ = 0;

  std::chrono::milliseconds stats_period_{1000};
  std::atomic<bool> stopped_{false};

  // DDS and threads last: they call into everything above. Stop() tears them down first.
  transport::Participant participant_;
  std::string server_id_;
  Entity pose_topic_;
  Entity pose_writer_;
  Entity stats_topic_;
  Entity stats_writer_;
  std::unique_ptr<Scheduler> scheduler_;
  std::unique_ptr<WorkerPool> workers_;
  std::unique_ptr<transport::ServerChannel> channel_;
  std::vector<std::unique_ptr<IngestReader>> ingest_;
};

namespace {
core::FrameGraphOptions GraphOptions(const config::ServerConfig& cfg) {
  core::FrameGraphOptions o;
  if (cfg.has_cache_time_s()) {
    o.cache_time = std::chrono::duration_cast<core::Duration>(std::chrono::duration<double>(cfg.cache_time_s()));
  }
  return o;
}
}  // namespace

Server::Impl::Impl(const config::ServerConfig& cfg, Loggers loggers)
    : cfg_(cfg),
      log_(loggers.server ? loggers.server : std::make_shared<spdlog::logger>("framegraph.server")),
      graph_(GraphOptions(cfg)),
      stats_period_(cfg.has_stats_period_ms() ? std::max(10u, cfg.stats_period_ms()) : 1000u),
      participant_(static_cast<dds_domainid_t>(cfg.domain_id()), cfg.cyclone_config_file()) {
  server_id_ = transport::ToString(transport::EntityGuid(participant_.get()));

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
  pose_writer_ = Entity(dds_create_writer(participant_.get(), pose_topic_.get(), transport::PoseWriterQos().get(), nullptr),
                        "dds_create_writer(pose)");
  stats_topic_ = transport::CreateTopic(participant_.get(), &framegraph_wire_Stats_desc, transport::kStatsTopic);
  stats_writer_ = Entity(
      dds_create_writer(participant_.get(), stats_topic_.get(), transport::StatsWriterQos().get(), nullptr),
      "dds_create_writer(stats)");

  scheduler_ = std::make_unique<Scheduler>(log_);
  workers_ = std::make_unique<WorkerPool>(cfg_.has_worker_threads() ? cfg_.worker_threads() : 1u, log_);

  for (const auto& s : cfg_.pose_streams()) {
    core::Status st = AddStream(s.name(), s.target(), s.source(), s.rate_hz());
    if (!st) throw std::invalid_argument("config: pose stream '" + s.name() + "': " + st.error().message);
  }

  channel_ = std::make_unique<transport::ServerChannel>(
      participant_.get(), [this](const framegraph_wire_Request& request) { OnRequest(request); },
      cfg_.request_dispatch() == "waitset" ? transport::ServerChannel::Dispatch::kWaitSet
                                           : transport::ServerChannel::Dispatch::kListener);

  AddIngestReader(transport::kTfTopic, false, false);
  AddIngestReader(transport::kTfStaticTopic, true, false);
  if (!cfg_.has_ros2_interop() || cfg_.ros2_interop()) {
    AddIngestReader(transport::kRosTfTopic, false, true);
    AddIngestReader(transport::kRosTfStaticTopic, true, true);
  }

  scheduler_->Schedule(Clock::now() + stats_period_, [this] { PublishStats(); });
  scheduler_->Schedule(Clock::now() + std::chrono::milliseconds(5), [this] { RetryParked(); });
  if (cfg_.frame_expiry_s() > 0) scheduler_->Schedule(Clock::now() + std::chrono::seconds(1), [this] { ExpireFrames(); });
  log_->info("framegraphd {} serving on domain {} ({} static transforms, {} pose streams, ROS 2 interop {})",
             server_id_, cfg_.domain_id(), cfg_.static_transforms_size(), cfg_.pose_streams_size(),
             (!cfg_.has_ros2_interop() || cfg_.ros2_interop()) ? "on" : "off");
}

void Server::Impl::Stop() {
  if (stopped_.exchange(true)) return;
  // Stop the inputs first (dds_delete waits for running listeners), then the threads.
  // Order: no more Sets (ingest), then no more timers or batches, then the reply channel they
  // answer through.
  ingest_.clear();
  if (scheduler_) scheduler_->Stop();
  if (workers_) workers_->Stop();
  channel_.reset();
  std::vector<std::shared_ptr<WaitState>> waits;
  {
    std::lock_guard lock(waits_mutex_);
    for (auto& [id, w] : waits_) waits.push_back(w);
    waits_.clear();
  }
  for (auto& w : waits) {
    w->done.store(true);
    graph_.CancelTransformableRequest(w->handle.load());
  }
  log_->info("framegraphd stopped: {} requests, {} transforms ingested", counters_.requests.load(),
             counters_.transforms.load());
}

// ---- requests ------------------------------------------------------------------------------
void Server::Impl::OnRequest(const framegraph_wire_Request& request) {
  const Clock::time_point t0 = Clock::now();
  const Guid128 client{request.header.client_hi, request.header.client_lo};
  const std::uint64_t seq = request.header.seq;
  const std::uint32_t n = request.ops._length;
  counters_.requests.fetch_add(1, std::memory_order_relaxed);
  if (n == 0 || n > transport::kMaxBatchOps) {
    std::vector<ServiceResult> results;
    results.push_back(ErrorResult(core::InvalidArgument(
        n == 0 ? std::string("request holds no ops")
               : "batch of " + std::to_string(n) + " ops exceeds the limit of " + std::to_string(transport::kMaxBatchOps))));
    Respond(client, seq, std::move(results), t0);
    return;
  }
  counters_.ops.fetch_add(n, std::memory_order_relaxed);
  if (n == 1) {
    core::Result<ServiceOp> op = transport::FromWire(request.ops._buffer[0]);
    std::vector<ServiceResult> results;
    if (!op) {
      results.push_back(ErrorResult(std::move(op).error()));
    } else {
      std::optional<ServiceResult> r = RunOp(*op, client, seq, t0);
      if (!r) return;  // answered later
      results.push_back(std::move(*r));
    }
    Respond(client, seq, std::move(results), t0);
    return;
  }
  // A batch: copy it out of the loan and hand it to a worker, keeping this listener free.
  std::vector<core::Result<ServiceOp>> ops;
  ops.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) ops.push_back(transport::FromWire(request.ops._buffer[i]));
  auto shared_ops = std::make_shared<std::vector<core::Result<ServiceOp>>>(std::move(ops));
  const bool posted = workers_->Post([this, client, seq, t0, shared_ops] { RunBatch(client, seq, t0, std::move(*shared_ops)); });
  if (!posted) {
    std::vector<ServiceResult> results;
    results.push_back(ErrorResult(core::InvalidArgument("server busy: too many queued batches")));
    Respond(client, seq, std::move(results), t0);
  }
}

void Server::Impl::RunBatch(const Guid128& client, std::uint64_t seq, Clock::time_point t0,
                            std::vector<core::Result<ServiceOp>> ops) {
  std::vector<ServiceResult> results;
  results.reserve(ops.size());
  for (auto& op : ops) {
    if (!op) {
      results.push_back(ErrorResult(std::move(op).error()));
    } else if (!transport::IsBatchable(*op)) {
      results.push_back(ErrorResult(core::InvalidArgument("this op cannot be part of a batch; send it on its own")));
    } else {
      const auto& request = std::get<core::Request>(*op);
      results.push_back(ServiceResult{ResultKind::kCore, core::Execute(graph_, request), {}, {}});
      if (std::holds_alternative<core::SetRequest>(request)) AfterSet();
    }
  }
  Respond(client, seq, std::move(results), t0);
}

std::optional<ServiceResult> Server::Impl::RunOp(ServiceOp& op, const Guid128& client, std::uint64_t seq,
                                                 Clock::time_point t0) {
  if (auto* request = std::get_if<core::Request>(&op)) {
    ServiceResult r{ResultKind::kCore, core::Execute(graph_, *request), {}, {}};
    if (std::holds_alternative<core::SetRequest>(*request)) AfterSet();
    return r;
  }
  if (auto* wait = std::get_if<transport::WaitOp>(&op)) {
    StartWait(std::move(*wait), client, seq, t0);
    return std::nullopt;
  }
  if (std::holds_alternative<transport::GraphOp>(op)) {
    ServiceResult r = OkResult(ResultKind::kGraph);
    r.text = GraphText();
    return r;
  }
  if (auto* create = std::get_if<transport::CreateStreamOp>(&op)) {
    core::Status s = AddStream(create->name, create->target, create->source, create->rate_hz);
    return s ? OkResult(ResultKind::kStream) : ErrorResult(std::move(s).error(), ResultKind::kStream);
  }
  if (auto* del = std::get_if<transport::DeleteStreamOp>(&op)) {
    core::Status s = RemoveStream(del->name);
    return s ? OkResult(ResultKind::kStream) : ErrorResult(std::move(s).error(), ResultKind::kStream);
  }
  if (std::holds_alternative<transport::StatsOp>(op)) {
    ServiceResult r = OkResult(ResultKind::kStats);
    r.stats = CurrentStats();
    return r;
  }
  return OkResult(ResultKind::kPong);
}

void Server::Impl::Respond(const Guid128& client, std::uint64_t seq, std::vector<ServiceResult> results,
                           Clock::time_point t0) {
  std::uint64_t errors = 0;
  for (const auto& r : results) errors += core::IsError(r.reply) ? 1u : 0u;
  if (errors != 0) counters_.errors.fetch_add(errors, std::memory_order_relaxed);
  if (!channel_) return;
  channel_->Deliver(client, [this, client, seq, t0, results = std::move(results)]() {
    transport::WireReply wire(client, seq, results);
    if (channel_) channel_->Write(wire.get());
    latency_.Record(Clock::now() - t0);
  });
}

// ---- wait_for_transform --------------------------------------------------------------------
void Server::Impl::StartWait(transport::WaitOp op, const Guid128& client, std::uint64_t seq, Clock::time_point t0) {
  auto w = std::make_shared<WaitState>();
  w->client = client;
  w->seq = seq;
  w->t0 = t0;
  w->query = op.query;
  w->timeout = op.timeout;
  std::uint64_t id;
  {
    std::lock_guard lock(waits_mutex_);
    id = next_wait_id_++;
    waits_[id] = w;
  }
  const std::uint64_t handle = graph_.AddTransformableRequest(
      w->query.target, w->query.source, w->query.time,
      [this, w](core::Transformability outcome) { FinishWait(w, outcome); });
  w->handle.store(handle);
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(op.timeout);
  scheduler_->Schedule(deadline, [this, w, id] {
    {
      std::lock_guard lock(waits_mutex_);
      waits_.erase(id);
    }
    if (w->done.load()) return;
    const std::uint64_t h = w->handle.load();
    if (h != 0) graph_.CancelTransformableRequest(h);
    FinishWait(w, core::Transformability::kCancelled);  // no-op if the cancel callback answered
  });
}

void Server::Impl::FinishWait(const std::shared_ptr<WaitState>& w, core::Transformability outcome) {
  if (w->done.exchange(true)) return;
  std::vector<ServiceResult> results;
  if (outcome == core::Transformability::kCancelled) {
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.3f", std::chrono::duration<double>(w->timeout).count());
    core::Error e{core::ErrorCode::kTimeout,
                  "Timed out after " + std::string(secs) + " s waiting for the transform from '" + w->query.source +
                      "' to '" + w->query.target + "'",
                  core::ExtrapolationKind::kNone};
    // Say why, when the graph can: the error a lookup gives now.
    core::Reply now = core::Execute(graph_, core::Request(core::LookupRequest{w->query}));
    if (const auto* le = std::get_if<core::Error>(&now)) e.message += ": " + le->message;
    results.push_back(ErrorResult(std::move(e), ResultKind::kWait));
  } else {
    // Available: the lookup now succeeds. Impossible: the lookup's error says why.
    ServiceResult r;
    r.kind = ResultKind::kWait;
    r.reply = core::Execute(graph_, core::Request(core::LookupRequest{w->query}));
    results.push_back(std::move(r));
  }
  Respond(w->client, w->seq, std::move(results), w->t0);
}

// ---- pose streams --------------------------------------------------------------------------
core::Status Server::Impl::AddStream(const std::string& name, const std::string& target, const std::string& source,
                                     double rate_hz) {
  if (name.empty()) return core::InvalidArgument("pose stream name must not be empty");
  if (core::Status s = core::ValidateFrameName(target); !s) return s;
  if (core::Status s = core::ValidateFrameName(source); !s) return s;
  if (!(rate_hz >= 0 && rate_hz <= 1000)) return core::InvalidArgument("pose stream rate_hz must be in [0, 1000]");
  auto s = std::make_shared<Stream>();
  s->name = name;
  s->target = target;
  s->source = source;
  s->rate_hz = rate_hz;
  {
    std::lock_guard lock(streams_mutex_);
    if (streams_.count(name) != 0) return core::InvalidArgument("pose stream '" + name + "' already exists");
    streams_[name] = s;
  }
  if (rate_hz > 0) {
    ScheduleStreamTick(s, Clock::now());
  } else {
    on_change_streams_.fetch_add(1);
    std::lock_guard lock(s->mutex);
    EvaluateStream(*s, true);
  }
  return core::Ok{};
}

core::Status Server::Impl::RemoveStream(const std::string& name) {
  std::shared_ptr<Stream> s;
  {
    std::lock_guard lock(streams_mutex_);
    auto it = streams_.find(name);
    if (it == streams_.end()) return core::InvalidArgument("no pose stream named '" + name + "'");
    s = it->second;
    streams_.erase(it);
  }
  std::lock_guard lock(s->mutex);
  s->deleted = true;
  if (s->rate_hz == 0) on_change_streams_.fetch_sub(1);
  // The stream's instance goes too, so subscribers see it end.
  framegraph_wire_PoseSample key{};
  key.stream_name = s->name.data();
  key.target = key.source = s->name.data();
  dds_unregister_instance(pose_writer_.get(), &key);
  return core::Ok{};
}

void Server::Impl::ScheduleStreamTick(const std::shared_ptr<Stream>& s, Clock::time_point at) {
  std::weak_ptr<Stream> weak = s;
  scheduler_->Schedule(at, [this, weak, at] {
    std::shared_ptr<Stream> st = weak.lock();
    if (!st) return;
    {
      std::lock_guard lock(st->mutex);
      if (st->deleted) return;
      EvaluateStream(*st, false);
    }
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / st->rate_hz));
    Clock::time_point next = at + period;
    if (next < Clock::now()) next = Clock::now() + period;  // fell behind: skip, do not burst
    ScheduleStreamTick(st, next);
  });
}

void Server::Impl::EvaluateStream(Stream& s, bool on_change) {
  core::Reply r = core::Execute(graph_, core::Request(core::LookupRequest{core::TransformQuery{s.target, s.source, core::kTimeZero, std::nullopt}}));
  const auto* l = std::get_if<core::LookupReply>(&r);
  if (l == nullptr) {
    if (!on_change || !s.last_failed) counters_.pose_failures.fetch_add(1, std::memory_order_relaxed);
    s.last_failed = true;
    return;
  }
  s.last_failed = false;
  // Never republish a pose as new: same stamp, nothing to say.
  if (s.has_last && l->transform.stamp == s.last_stamp) return;
  s.has_last = true;
  s.last_stamp = l->transform.stamp;
  framegraph_wire_PoseSample sample{};
  sample.stream_name = s.name.data();
  sample.target = s.target.data();
  sample.source = s.source.data();
  sample.stamp = transport::ToWire(l->transform.stamp);
  const auto& X = l->transform.X_target_source;
  const auto& q = X.rotation().quaternion();
  sample.X_target_source.translation = {X.translation().x(), X.translation().y(), X.translation().z()};
  sample.X_target_source.rotation = {q.w(), q.x(), q.y(), q.z()};
  sample.seq = ++s.seq;
  const dds_return_t rc = dds_write(pose_writer_.get(), &sample);
  if (rc < 0) {
    log_->warn("pose stream '{}': dds_write failed: {}", s.name, dds_strretcode(rc));
    return;
  }
  counters_.poses_published.fetch_add(1, std::memory_order_relaxed);
}

void Server::Impl::EvaluateOnChangeStreams() {
  std::vector<std::shared_ptr<Stream>> streams;
  {
    std::lock_guard lock(streams_mutex_);
    for (auto& [name, s] : streams_) {
      if (s->rate_hz == 0) streams.push_back(s);
    }
  }
  for (auto& s : streams) {
    std::lock_guard lock(s->mutex);
    if (!s->deleted) EvaluateStream(*s, true);
  }
}

// ---- ingest --------------------------------------------------------------------------------
void Server::Impl::AddIngestReader(const char* topic, bool is_static, bool ros) {
  auto r = std::make_unique<IngestReader>();
  r->impl = this;
  r->is_static = is_static;
  r->ros = ros;
  r->topic_name = topic;
  const dds_topic_descriptor_t* desc = ros ? &tf2_msgs_msg_dds__TFMessage__desc : &framegraph_wire_TransformBatch_desc;
  r->topic = transport::CreateTopic(participant_.get(), desc, topic);
  transport::Qos qos = ros ? (is_static ? transport::RosTfStaticReaderQos() : transport::RosTfReaderQos())
                           : (is_static ? transport::TfStaticReaderQos() : transport::TfReaderQos());
  transport::Listener listener(r.get());
  dds_lset_data_available_arg(listener.get(), &Impl::OnIngestData, r.get(), true);
  r->reader = Entity(dds_create_reader(participant_.get(), r->topic.get(), qos.get(), listener.get()),
                     "dds_create_reader(ingest)");
  ingest_.push_back(std::move(r));
}

void Server::Impl::Ingest(const core::SetRequest& set) {
  core::Reply r = core::Execute(graph_, core::Request(set));
  if (const auto* e = std::get_if<core::Error>(&r)) {
    counters_.dropped_samples.fetch_add(1, std::memory_order_relaxed);
    log_->debug("dropped transform {} -> {}: {}", set.parent, set.child, e->message);
    return;
  }
  counters_.transforms.fetch_add(1, std::memory_order_relaxed);
}

void Server::Impl::OnIngestData(dds_entity_t reader, void* arg) {
  auto* r = static_cast<IngestReader*>(arg);
  Impl* self = r->impl;
  try {
    const auto after_batch = [self] { self->AfterSet(); };
    // Both topic types carry a sequence of transforms; only the element conversion differs.
    const auto ingest = [self](const auto& transforms, const auto& convert) {
      if (transforms._length > transport::kMaxTransformsPerSample) {
        self->counters_.dropped_samples.fetch_add(transforms._length, std::memory_order_relaxed);
        return;
      }
      for (std::uint32_t k = 0; k < transforms._length; ++k) self->Ingest(convert(transforms._buffer[k]));
    };
    if (r->ros) {
      transport::TakeEach<tf2_msgs_msg_dds__TFMessage_>(
          reader,
          [r, &ingest](const tf2_msgs_msg_dds__TFMessage_& m) {
            ingest(m.transforms, [r](const geometry_msgs_msg_dds__TransformStamped_& t) {
              return transport::FromRos(t, r->is_static, r->topic_name);
            });
          },
          after_batch);
      return;
    }
    transport::TakeEach<framegraph_wire_TransformBatch>(
        reader,
        [r, &ingest](const framegraph_wire_TransformBatch& b) {
          const std::string_view authority = b.authority != nullptr ? std::string_view(b.authority) : std::string_view();
          ingest(b.transforms, [r, authority](const framegraph_wire_StampedTransform& t) {
            return transport::FromWire(t, r->is_static, authority);
          });
        },
        after_batch);
  } catch (const std::exception& e) {
    self->log_->error("ingest listener on {}: {}", r->topic_name, e.what());
  } catch (...) {
    self->log_->error("ingest listener on {}: unknown exception", r->topic_name);
  }
}

// ---- graph, stats, expiry ------------------------------------------------------------------
std::string Server::Impl::GraphText() const {
  std::string out = "digraph framegraph {\n";
  for (const core::FrameInfo& f : graph_.Frames()) {
    if (f.parent.empty()) {
      out += "  " + Quote(f.name) + ";\n";
      continue;
    }
    char label[96];
    if (f.is_static) {
      std::snprintf(label, sizeof label, "static");
    } else {
      std::snprintf(label, sizeof label, "%zu samples, latest %.6f", f.sample_count, core::ToSeconds(f.latest_stamp));
    }
    out += "  " + Quote(f.parent) + " -> " + Quote(f.name) + " [label=" + Quote(label) + "];\n";
  }
  return out + "}\n";
}

transport::StatsSnapshot Server::Impl::CurrentStats() {
  std::lock_guard lock(stats_mutex_);
  transport::StatsSnapshot s = last_stats_;
  s.server_id = server_id_;
  s.frames = graph_.Frames().size();
  s.transforms_total = counters_.transforms.load();
  s.requests_total = counters_.requests.load();
  s.errors = counters_.errors.load();
  s.dropped_samples = counters_.dropped_samples.load() + (channel_ ? channel_->dropped() : 0);
  s.pose_failures = counters_.pose_failures.load();
  s.parked_requests = channel_ ? channel_->parked() : 0;
  {
    std::lock_guard slock(streams_mutex_);
    s.pose_streams = streams_.size();
  }
  s.stamp = std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
  return s;
}

void Server::Impl::PublishStats() {
  if (channel_) counters_.parked_expired.fetch_add(channel_->ExpireParked(std::chrono::seconds(10)));
  const auto now = Clock::now();
  const LatencyHistogram::Percentiles p = latency_.TakePercentiles();
  {
    std::lock_guard lock(stats_mutex_);
    const double dt = std::chrono::duration<double>(now - last_stats_time_).count();
    const std::uint64_t transforms = counters_.transforms.load();
    const std::uint64_t requests = counters_.requests.load();
    last_stats_.transforms_per_s = dt > 0 ? static_cast<double>(transforms - last_transforms_) / dt : 0;
    last_stats_.requests_per_s = dt > 0 ? static_cast<double>(requests - last_requests_) / dt : 0;
    if (p.count > 0) {
      last_stats_.reply_latency_p50_us = p.p50_us;
      last_stats_.reply_latency_p99_us = p.p99_us;
    }
    last_transforms_ = transforms;
    last_requests_ = requests;
    last_stats_time_ = now;
  }
  const transport::StatsSnapshot s = CurrentStats();
  const framegraph_wire_Stats wire = transport::ToWire(s);
  const dds_return_t rc = dds_write(stats_writer_.get(), &wire);
  if (rc < 0) log_->warn("stats: dds_write failed: {}", dds_strretcode(rc));
  scheduler_->Schedule(now + stats_period_, [this] { PublishStats(); });
}

void Server::Impl::ExpireFrames() {
  const auto horizon =
      std::chrono::duration_cast<core::Duration>(std::chrono::duration<double>(cfg_.frame_expiry_s()));
  const std::size_t removed =
      graph_.RemoveStaleFrames(std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now()), horizon);
  if (removed > 0) log_->debug("expired {} frames", removed);
  scheduler_->Schedule(Clock::now() + std::chrono::seconds(1), [this] { ExpireFrames(); });
}

// ---------------------------------------------------------------------------------------------
Server::Server(const config::ServerConfig& config, Loggers loggers)
    : impl_(std::make_unique<Impl>(config, std::move(loggers))) {}
Server::~Server() = default;
void Server::Stop() { impl_->Stop(); }

}  // namespace framegraph::server
