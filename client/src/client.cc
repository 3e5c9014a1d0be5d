#include "framegraph/client/client.h"

#include <cstdio>
#include <future>
#include <optional>

#include "call_engine.h"
#include "framegraph/client/broadcaster.h"
#include "client_access.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/wire_mapping.h"
#include "shm_reader.h"

namespace framegraph::client {
namespace {

using core::ServiceOp;
using core::ServiceResult;

core::Error ParseError(std::string what) {
  return core::Error{core::ErrorCode::kParse, std::move(what), core::ExtrapolationKind::kNone};
}

core::TransformQuery Query(const std::string& target, const std::string& source, core::TimePoint time) {
  return core::TransformQuery{target, source, time, std::nullopt};
}

std::vector<ServiceOp> One(ServiceOp op) {
  std::vector<ServiceOp> ops;
  ops.push_back(std::move(op));
  return ops;
}
/// A core request as a one-op call (named apart from One: a request type converts to both).
std::vector<ServiceOp> OneRequest(core::Request r) { return One(ServiceOp(std::move(r))); }

// The engine hands back exactly one result per op, each one checked against its op
// (core::Answers), so a single-op call's result is either an Error or the op's own type; the
// kParse fallbacks below are for a result that is neither, which the engine rules out.

/// The one result of a single-op call as the core reply alternative T, or its error.
template <typename T>
core::Result<T> ReplyAs(const std::vector<ServiceResult>& results) {
  if (results.size() != 1) return ParseError("expected one result, got " + std::to_string(results.size()));
  const core::Reply& reply = core::AsReply(results.front());
  if (const auto* e = std::get_if<core::Error>(&reply)) return *e;
  if (const auto* v = std::get_if<T>(&reply)) return *v;
  return ParseError("unexpected reply type");
}

/// The one result of a single-op call as the service result type T, or its error.
template <typename T>
core::Result<T> ResultAs(std::vector<ServiceResult> results) {
  if (results.size() != 1) return ParseError("expected one result, got " + std::to_string(results.size()));
  if (auto* v = std::get_if<T>(&results.front())) return std::move(*v);
  if (const core::Error* e = core::ErrorOf(results.front())) return *e;
  return ParseError("unexpected result type");
}

core::Result<core::StampedTransform> AsStamped(const std::vector<ServiceResult>& results) {
  core::Result<core::LookupReply> r = ReplyAs<core::LookupReply>(results);
  if (!r) return std::move(r).error();
  return r->transform;
}

core::Status AsStatus(const std::vector<ServiceResult>& results) {
  if (results.size() != 1) return ParseError("expected one result, got " + std::to_string(results.size()));
  if (const core::Error* e = core::ErrorOf(results.front())) return *e;
  return core::Ok{};
}

/// A future of Convert(results) for a future of results.
template <typename Convert>
auto Then(std::future<std::vector<ServiceResult>> f, Convert convert) {
  return std::async(std::launch::deferred, [f = std::move(f), convert]() mutable { return convert(f.get()); });
}

}  // namespace

std::string ClientId::ToString() const {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(hi),
                static_cast<unsigned long long>(lo));
  return buf;
}

// ---------------------------------------------------------------------------------------------
// The participant, then the engine (whose channel lives in the participant): destroyed in reverse.
class Client::Impl {
 public:
  explicit Impl(const ClientOptions& options)
      : participant(static_cast<dds_domainid_t>(options.domain_id), options.cyclone_config),
        engine(participant.get(), internal::CallEngine::Options{options.domain_id, options.spin, options.failover_delay,
                                                                     options.hedge}),
        via(options.via),
        shm(options.via == Via::kDds ? nullptr
                                     : std::make_unique<internal::ShmReader>(options.domain_id, options.shm_instance,
                                                                             options.shm_stale_after)) {}

  /// The results from shared memory, when this call may and can be answered there; with
  /// Via::kShm, every read-only call is (an error in each op's place if not).
  std::optional<std::vector<ServiceResult>> FromMemory(const std::vector<ServiceOp>& ops) {
    if (!shm) return std::nullopt;
    std::optional<std::vector<ServiceResult>> results = shm->Call(ops);
    if (results || via != Via::kShm) return results;
    if (!transport::CheckWireLimits(ops).ok()) return std::nullopt;  // the engine refuses it unsent
    for (const ServiceOp& op : ops) {
      const auto* request = std::get_if<core::Request>(&op);
      if (request == nullptr || !core::IsReadOnly(*request)) return std::nullopt;  // not a read: DDS
    }
    return std::vector<ServiceResult>(ops.size(), ServiceResult(core::Reply(core::InvalidArgument(
                                                      "--via shm: " + shm->why_not()))));
  }

  transport::Participant participant;
  internal::CallEngine engine;
  const Via via;
  std::unique_ptr<internal::ShmReader> shm;
};

std::string_view ToString(Via via) {
  switch (via) {
    case Via::kAuto:
      return "auto";
    case Via::kShm:
      return "shm";
    case Via::kDds:
      return "dds";
  }
  return "auto";
}

std::optional<Via> ParseVia(std::string_view text) {
  if (text == "auto") return Via::kAuto;
  if (text == "shm") return Via::kShm;
  if (text == "dds") return Via::kDds;
  return std::nullopt;
}

dds_entity_t internal::ClientAccess::Participant(const Client& client) { return client.impl_->participant.get(); }

Client::Client(ClientOptions options) : options_(std::move(options)), impl_(std::make_unique<Impl>(options_)) {}
// Close first, while the Impl is whole: a completion that calls into the Client meanwhile finds it
// intact (and its new call fails at once).
Client::~Client() { impl_->engine.Close(); }

std::vector<ServiceResult> Client::Call(std::vector<ServiceOp> ops, Duration timeout) {
  if (std::optional<std::vector<ServiceResult>> results = impl_->FromMemory(ops)) return std::move(*results);
  return impl_->engine.Call(std::move(ops), timeout);
}
std::future<std::vector<ServiceResult>> Client::CallAsync(std::vector<ServiceOp> ops, Duration timeout) {
  // std::function needs a copyable callable, hence the shared promise.
  auto promise = std::make_shared<std::promise<std::vector<ServiceResult>>>();
  auto future = promise->get_future();
  if (std::optional<std::vector<ServiceResult>> results = impl_->FromMemory(ops)) {
    promise->set_value(std::move(*results));
    return future;
  }
  impl_->engine.CallAsync(std::move(ops), timeout,
                          [promise](std::vector<ServiceResult> results) { promise->set_value(std::move(results)); });
  return future;
}
void Client::CallAsync(std::vector<ServiceOp> ops, Duration timeout, ResultsCallback done) {
  // Always over DDS: a completion must not run inside the call that started it, and handing a
  // memory answer to another thread would cost what the memory read saves.
  impl_->engine.CallAsync(std::move(ops), timeout, std::move(done));
}

core::Status Client::Ping(Duration timeout) {
  // One call does it: a call made before a server has answered waits while the engine probes.
  return AsStatus(Call(One(ServiceOp(core::PingOp{})), timeout));
}

bool Client::WaitForServer(Duration timeout) { return Ping(timeout).ok(); }

Client::StampedResult Client::Lookup(const std::string& target, const std::string& source, core::TimePoint time) {
  return Lookup(target, source, time, options_.default_timeout);
}

Client::StampedResult Client::Lookup(const std::string& target, const std::string& source, core::TimePoint time,
                                     Duration timeout) {
  return AsStamped(Call(OneRequest(core::LookupRequest{Query(target, source, time)}), timeout));
}

Client::StampedResult Client::Lookup(const std::string& target, core::TimePoint target_time, const std::string& source,
                                     core::TimePoint source_time, const std::string& fixed, Duration timeout) {
  core::TransformQuery q{target, source, target_time, core::TimeTravel{source_time, fixed}};
  return AsStamped(Call(OneRequest(core::LookupRequest{q}), timeout));
}

std::future<Client::StampedResult> Client::LookupAsync(const std::string& target, const std::string& source,
                                                       core::TimePoint time, Duration timeout) {
  return Then(CallAsync(OneRequest(core::LookupRequest{Query(target, source, time)}), timeout),
              [](const std::vector<ServiceResult>& r) { return AsStamped(r); });
}
void Client::LookupAsync(const std::string& target, const std::string& source, core::TimePoint time,
                         Duration timeout, std::function<void(StampedResult)> done) {
  CallAsync(OneRequest(core::LookupRequest{Query(target, source, time)}), timeout,
            [done = std::move(done)](std::vector<ServiceResult> results) { done(AsStamped(results)); });
}

core::Result<core::CanTransformReply> Client::CanTransform(const std::string& target, const std::string& source,
                                                           core::TimePoint time, Duration timeout) {
  return ReplyAs<core::CanTransformReply>(Call(OneRequest(core::CanTransformRequest{Query(target, source, time)}), timeout));
}

std::future<core::Result<core::CanTransformReply>> Client::CanTransformAsync(const std::string& target,
                                                                             const std::string& source,
                                                                             core::TimePoint time, Duration timeout) {
  return Then(CallAsync(OneRequest(core::CanTransformRequest{Query(target, source, time)}), timeout),
              [](const std::vector<ServiceResult>& r) { return ReplyAs<core::CanTransformReply>(r); });
}

Client::StampedResult Client::WaitForTransform(const std::string& target, const std::string& source,
                                               core::TimePoint time, Duration timeout) {
  // The server times the wait; the client allows it a little longer to hear the answer.
  return AsStamped(Call(One(ServiceOp(core::WaitOp{Query(target, source, time), timeout})),
                        timeout + std::chrono::milliseconds(500)));
}

std::future<Client::StampedResult> Client::WaitForTransformAsync(const std::string& target, const std::string& source,
                                                                 core::TimePoint time, Duration timeout) {
  return Then(CallAsync(One(ServiceOp(core::WaitOp{Query(target, source, time), timeout})),
                        timeout + std::chrono::milliseconds(500)),
              [](const std::vector<ServiceResult>& r) { return AsStamped(r); });
}

core::Status Client::Set(const std::string& parent, const std::string& child, core::TimePoint stamp,
                         const core::RigidTransform& X_PC, bool is_static, Duration timeout) {
  return AsStatus(Call(OneRequest(MakeSet(parent, child, stamp, X_PC, is_static)), timeout));
}

core::Result<Eigen::Vector3d> Client::TransformPoint(const std::string& target, const std::string& source,
                                                     core::TimePoint time, const Eigen::Vector3d& p_SQ,
                                                     Duration timeout) {
  auto r = ReplyAs<core::TransformPointReply>(
      Call(OneRequest(core::TransformPointRequest{Query(target, source, time), p_SQ}), timeout));
  if (!r) return std::move(r).error();
  if (const auto* p = std::get_if<Eigen::Vector3d>(&r->output)) return *p;
  return ParseError("expected a point");
}

core::Result<core::PoseOutput> Client::TransformPose(const std::string& target, const std::string& source,
                                                     core::TimePoint time, const core::PoseInput& X_SQ,
                                                     Duration timeout) {
  auto r = ReplyAs<core::TransformPointReply>(
      Call(OneRequest(core::TransformPointRequest{Query(target, source, time), X_SQ}), timeout));
  if (!r) return std::move(r).error();
  if (const auto* p = std::get_if<core::PoseOutput>(&r->output)) return *p;
  return ParseError("expected a pose");
}

core::Result<core::ConvertReply> Client::Convert(const core::ConvertRequest& request, Duration timeout) {
  return ReplyAs<core::ConvertReply>(Call(OneRequest(request), timeout));
}

core::Result<std::vector<core::FrameInfo>> Client::ListFrames(Duration timeout) {
  auto r = ReplyAs<core::FramesReply>(Call(OneRequest(core::FramesRequest{}), timeout));
  if (!r) return std::move(r).error();
  return std::move(r->frames);
}

core::Result<std::string> Client::Graph(Duration timeout) {
  core::Result<core::GraphResult> r = ResultAs<core::GraphResult>(Call(One(ServiceOp(core::GraphOp{})), timeout));
  if (!r) return std::move(r).error();
  return std::move(r->dot);
}

core::Result<core::StatsSnapshot> Client::Stats(Duration timeout) {
  core::Result<core::StatsResult> r = ResultAs<core::StatsResult>(Call(One(ServiceOp(core::StatsOp{})), timeout));
  if (!r) return std::move(r).error();
  return std::move(r->stats);
}

core::Reply Client::Execute(const core::Request& request, Duration timeout) {
  std::vector<ServiceResult> results = Call(OneRequest(request), timeout);
  if (results.size() != 1) return ParseError("expected one result, got " + std::to_string(results.size()));
  return core::AsReply(results.front());
}

std::vector<core::Reply> Client::Batch(const std::vector<core::Request>& requests, Duration timeout) {
  std::vector<ServiceOp> ops(requests.begin(), requests.end());
  std::vector<ServiceResult> results = Call(std::move(ops), timeout);
  std::vector<core::Reply> replies;
  replies.reserve(requests.size());
  for (const auto& r : results) replies.push_back(core::AsReply(r));
  // One result per op, except for a call refused as a whole before sending when it had no ops.
  replies.resize(requests.size(), core::Reply(ParseError("missing reply")));
  return replies;
}

core::Status Client::CreatePoseStream(const std::string& name, const std::string& target, const std::string& source,
                                      double rate_hz, Duration timeout) {
  return AsStatus(Call(One(ServiceOp(core::CreateStreamOp{name, target, source, rate_hz})), timeout));
}

core::Status Client::DeletePoseStream(const std::string& name, Duration timeout) {
  return AsStatus(Call(One(ServiceOp(core::DeleteStreamOp{name})), timeout));
}

std::unique_ptr<PoseSubscription> Client::SubscribePose(const std::string& name,
                                                        std::function<void(const PoseUpdate&)> callback) {
  return std::make_unique<PoseSubscription>(*this, name, std::move(callback));
}

ClientId Client::id() const {
  const transport::Guid128 g = impl_->engine.id();
  return ClientId{g.hi, g.lo};
}
std::uint64_t Client::foreign_replies() const { return impl_->engine.foreign_replies(); }
std::uint64_t Client::late_replies() const { return impl_->engine.late_replies(); }
std::uint64_t Client::mismatched_replies() const { return impl_->engine.mismatched_replies(); }
std::uint64_t Client::throttled_sends() const { return impl_->engine.throttled_sends(); }
std::uint64_t Client::failovers() const { return impl_->engine.failovers(); }
std::uint64_t Client::hedged() const { return impl_->engine.hedged(); }
int Client::requests_in_flight() const { return impl_->engine.places_held(); }
std::uint64_t Client::shm_answered() const { return impl_->shm ? impl_->shm->answered() : 0; }
std::uint64_t Client::shm_mappings() const { return impl_->shm ? impl_->shm->mappings() : 0; }
std::string Client::shm_why_not() const { return impl_->shm ? impl_->shm->why_not() : "ClientOptions::via is dds"; }
std::string Client::server() const {
  const transport::Guid128 g = impl_->engine.preferred_server();
  return g == transport::Guid128{} ? std::string() : transport::ToString(g).substr(0, 24);
}
std::vector<std::string> Client::replicas() const {
  std::vector<std::string> out;
  for (const transport::Guid128& g : impl_->engine.connected_servers()) out.push_back(transport::ToString(g).substr(0, 24));
  return out;
}

}  // namespace framegraph::client
