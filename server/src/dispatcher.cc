#include "framegraph/server/dispatcher.h"

#include <cstdio>
#include <utility>

namespace framegraph::server {
namespace {

std::string Seconds3(core::Duration d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", std::chrono::duration<double>(d).count());
  return buf;
}

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

core::ServiceResult ErrorResult(core::Error e) { return core::Reply(std::move(e)); }

// The refusal of an op that changes the graph or the pose streams from a caller that may not.
core::ServiceResult NotAllowed(std::string_view op, const RequestContext& request) {
  const std::string who = request.subject != nullptr
                              ? "subject " + *request.subject
                              : std::string("the requesting participant's authenticated subject");
  return ErrorResult(core::InvalidArgument(std::string(op) + " refused: " + who +
                                           " may not change the graph or its pose streams (framegraphd's config: "
                                           "authorization.mutatingSubjects lists the subjects that may)"));
}

}  // namespace

/// One pending wait_for_transform. `done` makes its answer happen once, whichever of the graph's
/// callback, the timeout or a cancellation comes first.
struct Dispatcher::Wait {
  std::uint64_t id = 0;
  RequestContext request;
  core::TransformQuery query;
  core::Duration timeout{};
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> handle{0};  // the graph's transformable-request handle
};

Dispatcher::Dispatcher(core::FrameGraph& graph, PoseStreamRegistry& streams, StatsSource& stats, Timers& timers,
                       Responder& responder, DispatchLimits limits, WallClock wall_clock,
                       AcceptedChanges* accepted)
    : graph_(graph),
      streams_(streams),
      stats_(stats),
      timers_(timers),
      responder_(responder),
      limits_(limits),
      wall_clock_(wall_clock ? std::move(wall_clock) : WallClock([] {
        return std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
      })),
      accepted_(accepted) {}

Dispatcher::~Dispatcher() { CancelAllWaits(); }

std::optional<core::ServiceResult> Dispatcher::Dispatch(const core::ServiceOp& op, const RequestContext& request) {
  // One overload per ServiceOp alternative: a new op kind does not compile until it is answered.
  struct Visitor {
    Dispatcher& self;
    const RequestContext& request;
    std::optional<core::ServiceResult> operator()(const core::Request& r) const { return self.Run(r, request); }
    std::optional<core::ServiceResult> operator()(const core::WaitOp& w) const { return self.StartWait(w, request); }
    std::optional<core::ServiceResult> operator()(const core::GraphOp&) const {
      return core::GraphResult{GraphvizText(self.graph_.Frames())};
    }
    std::optional<core::ServiceResult> operator()(const core::CreateStreamOp& c) const {
      if (!request.may_mutate) return NotAllowed("create_stream", request);
      core::Status s = self.streams_.Create(c);
      if (s && self.accepted_ != nullptr) s = self.accepted_->StreamCreated(c);
      if (!s) return ErrorResult(std::move(s).error());
      return core::StreamResult{};
    }
    std::optional<core::ServiceResult> operator()(const core::DeleteStreamOp& d) const {
      if (!request.may_mutate) return NotAllowed("delete_stream", request);
      core::Status s = self.streams_.Delete(d);
      if (s && self.accepted_ != nullptr) s = self.accepted_->StreamDeleted(d);
      if (!s) return ErrorResult(std::move(s).error());
      return core::StreamResult{};
    }
    std::optional<core::ServiceResult> operator()(const core::StatsOp&) const {
      return core::StatsResult{self.stats_.Snapshot()};
    }
    std::optional<core::ServiceResult> operator()(const core::PingOp&) const { return core::PongResult{}; }
  };
  return std::visit(Visitor{*this, request}, op);
}

core::ServiceResult Dispatcher::DispatchInBatch(const core::Result<core::ServiceOp>& op,
                                                const RequestContext& request) {
  if (!op) return ErrorResult(op.error());
  if (!core::IsBatchable(*op)) {
    return ErrorResult(core::InvalidArgument(std::string(core::OpName(*op)) +
                                             " cannot be part of a batch; send it on its own"));
  }
  return Run(std::get<core::Request>(*op), request);
}

core::ServiceResult Dispatcher::Run(const core::Request& op, const RequestContext& request) {
  const auto* set = std::get_if<core::SetRequest>(&op);
  if (set != nullptr && !request.may_mutate) return NotAllowed("set", request);
  if (set != nullptr && limits_.future_stamp_tolerance > core::Duration::zero() && !set->is_static) {
    // A stamp far ahead would sit at the head of the frame's history and make every current
    // sample "older than the cache" (tf2's TF_OLD_DATA): refuse it rather than poison the frame.
    const core::TimePoint now = wall_clock_();
    if (set->stamp > now + limits_.future_stamp_tolerance) {
      return ErrorResult(core::InvalidArgument(
          "stamp " + core::FormatSeconds(set->stamp) + " s is " + Seconds3(set->stamp - now) +
          " s ahead of the server's clock (more than futureStampToleranceS = " +
          Seconds3(limits_.future_stamp_tolerance) + " s)"));
    }
  }
  core::Reply reply = core::Execute(graph_, op);
  if (set != nullptr && !core::IsError(reply)) {
    streams_.GraphChanged();
    if (accepted_ != nullptr) {
      // Acknowledged only once durable (and replicated): otherwise the client hears why not.
      if (core::Status s = accepted_->SetAccepted(*set); !s) return ErrorResult(std::move(s).error());
    }
  }
  return reply;
}

// ---- wait_for_transform --------------------------------------------------------------------
std::optional<core::ServiceResult> Dispatcher::StartWait(const core::WaitOp& op, const RequestContext& request) {
  if (op.timeout > limits_.max_wait_timeout) {
    return ErrorResult(core::InvalidArgument("wait_for_transform: timeout " + Seconds3(op.timeout) +
                                             " s exceeds the server's maximum of " +
                                             Seconds3(limits_.max_wait_timeout) + " s (maxWaitTimeoutS)"));
  }
  auto wait = std::make_shared<Wait>();
  wait->request = request;
  wait->query = op.query;
  wait->timeout = op.timeout;
  {
    std::lock_guard lock(waits_mutex_);
    if (waits_.size() >= limits_.max_pending_waits) {
      return ErrorResult(core::InvalidArgument("server busy: " + std::to_string(waits_.size()) +
                                               " wait_for_transform requests are pending (maxPendingWaits)"));
    }
    std::size_t& mine = waits_per_client_[request.client];
    if (mine >= limits_.max_pending_waits_per_client) {
      return ErrorResult(core::InvalidArgument("too many pending wait_for_transform requests from this client: " +
                                               std::to_string(mine) + " (maxPendingWaitsPerClient)"));
    }
    ++mine;
    wait->id = next_wait_id_++;
    waits_.emplace(wait->id, wait);
  }
  // The callback may run right here (the transform is available now) or on whichever thread's
  // Set makes it possible; either way it answers through the Responder.
  const std::uint64_t handle = graph_.AddTransformableRequest(
      op.query.target, op.query.source, core::QueryTime::FromEdge(op.query.time),
      [this, wait](core::Transformability outcome) { FinishWait(wait, outcome); });
  wait->handle.store(handle);
  if (wait->done.load()) {
    // Answered already (inline); a late cancel is harmless.
  } else {
    const auto deadline = request.received + std::chrono::duration_cast<Timers::Clock::duration>(op.timeout);
    std::weak_ptr<Wait> weak = wait;
    timers_.At(deadline, [this, weak] {
      std::shared_ptr<Wait> w = weak.lock();
      if (!w || w->done.load()) return;
      const std::uint64_t h = w->handle.load();
      // The cancel's callback (kCancelled) answers; if the graph already completed it, FinishWait
      // has answered and this is a no-op.
      if (h == 0 || !graph_.CancelTransformableRequest(h)) FinishWait(w, core::Transformability::kCancelled);
    });
  }
  return std::nullopt;
}

void Dispatcher::FinishWait(const std::shared_ptr<Wait>& wait, core::Transformability outcome) {
  if (wait->done.exchange(true)) return;
  {
    std::lock_guard lock(waits_mutex_);
    if (waits_.erase(wait->id) != 0) {
      auto it = waits_per_client_.find(wait->request.client);
      if (it != waits_per_client_.end() && --it->second == 0) waits_per_client_.erase(it);
    }
  }
  std::vector<core::ServiceResult> results;
  const core::Request lookup{core::LookupRequest{wait->query}};
  if (outcome == core::Transformability::kCancelled) {
    core::Error e{core::ErrorCode::kTimeout,
                  "Timed out after " + Seconds3(wait->timeout) + " s waiting for the transform from '" +
                      wait->query.source + "' to '" + wait->query.target + "'",
                  core::ExtrapolationKind::kNone};
    // Say why, when the graph can: the error a lookup gives now.
    core::Reply now = core::Execute(graph_, lookup);
    if (const auto* le = std::get_if<core::Error>(&now)) e.message += ": " + le->message;
    results.push_back(ErrorResult(std::move(e)));
  } else {
    // Available: the lookup now succeeds. Impossible: the lookup's error says why.
    results.push_back(core::Execute(graph_, lookup));
  }
  responder_.Respond(wait->request, std::move(results));
}

void Dispatcher::ForgetClient(const ClientId& client) {
  std::vector<std::shared_ptr<Wait>> gone;
  {
    std::lock_guard lock(waits_mutex_);
    if (waits_per_client_.erase(client) == 0) return;
    for (auto it = waits_.begin(); it != waits_.end();) {
      if (it->second->request.client == client) {
        gone.push_back(std::move(it->second));
        it = waits_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (auto& w : gone) {
    w->done.store(true);  // nobody to answer
    if (const std::uint64_t h = w->handle.load(); h != 0) graph_.CancelTransformableRequest(h);
  }
}

void Dispatcher::CancelAllWaits() {
  std::map<std::uint64_t, std::shared_ptr<Wait>> gone;
  {
    std::lock_guard lock(waits_mutex_);
    gone.swap(waits_);
    waits_per_client_.clear();
  }
  for (auto& [id, w] : gone) {
    w->done.store(true);
    if (const std::uint64_t h = w->handle.load(); h != 0) graph_.CancelTransformableRequest(h);
  }
}

std::size_t Dispatcher::pending_waits() const {
  std::lock_guard lock(waits_mutex_);
  return waits_.size();
}

std::string Dispatcher::GraphvizText(const std::vector<core::FrameInfo>& frames) {
  std::string out = "digraph framegraph {\n";
  for (const core::FrameInfo& f : frames) {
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

}  // namespace framegraph::server
