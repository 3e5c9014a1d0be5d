#include "framegraph/core/service.h"

namespace framegraph::core {

std::string_view OpName(const ServiceOp& op) {
  // Overloads, not a chain of holds_alternative: a new op kind fails to compile here until named.
  struct Namer {
    std::string_view operator()(const Request& r) const { return OpName(r); }
    std::string_view operator()(const WaitOp&) const { return "wait_for_transform"; }
    std::string_view operator()(const GraphOp&) const { return "graph"; }
    std::string_view operator()(const CreateStreamOp&) const { return "create_stream"; }
    std::string_view operator()(const DeleteStreamOp&) const { return "delete_stream"; }
    std::string_view operator()(const StatsOp&) const { return "stats"; }
    std::string_view operator()(const PingOp&) const { return "ping"; }
  };
  return std::visit(Namer{}, op);
}

namespace {

/// Whether `reply` (not an Error) is what `request` produces.
bool ReplyAnswers(const Request& request, const Reply& reply) {
  struct Check {
    const Reply& reply;
    bool operator()(const SetRequest&) const { return std::holds_alternative<SetReply>(reply); }
    bool operator()(const LookupRequest&) const { return std::holds_alternative<LookupReply>(reply); }
    bool operator()(const CanTransformRequest&) const { return std::holds_alternative<CanTransformReply>(reply); }
    bool operator()(const TransformPointRequest& r) const {
      const auto* out = std::get_if<TransformPointReply>(&reply);
      if (out == nullptr) return false;
      // A point is answered with a point, a pose with a pose.
      return std::holds_alternative<PoseInput>(r.input) == std::holds_alternative<PoseOutput>(out->output);
    }
    bool operator()(const FramesRequest&) const { return std::holds_alternative<FramesReply>(reply); }
    bool operator()(const ConvertRequest&) const { return std::holds_alternative<ConvertReply>(reply); }
    // compose, inverse and mean give one rotation, as convert does.
    bool operator()(const ComposeRequest&) const { return std::holds_alternative<ConvertReply>(reply); }
    bool operator()(const InverseRequest&) const { return std::holds_alternative<ConvertReply>(reply); }
    bool operator()(const MeanRequest&) const { return std::holds_alternative<ConvertReply>(reply); }
    bool operator()(const ApplyRequest& r) const {
      const auto* out = std::get_if<VectorsReply>(&reply);
      return out != nullptr && out->vectors.size() == r.vectors.size();
    }
    bool operator()(const SlerpRequest& r) const {
      const auto* out = std::get_if<RotationListReply>(&reply);
      return out != nullptr && out->results.size() == r.t.size();
    }
    bool operator()(const AngleRequest&) const { return std::holds_alternative<AngleReply>(reply); }
    bool operator()(const ComposePosesRequest&) const { return std::holds_alternative<PoseReply>(reply); }
    bool operator()(const InversePoseRequest&) const { return std::holds_alternative<PoseReply>(reply); }
    bool operator()(const InterpolateRequest& r) const {
      const auto* out = std::get_if<PoseListReply>(&reply);
      return out != nullptr && out->poses.size() == r.t.size();
    }
  };
  return std::visit(Check{reply}, request);
}

}  // namespace

const Reply& AsReply(const ServiceResult& result) {
  static const Reply kNotAReply =
      Error{ErrorCode::kParse, "the result is not a core reply", ExtrapolationKind::kNone};
  const auto* reply = std::get_if<Reply>(&result);
  return reply != nullptr ? *reply : kNotAReply;
}

bool Answers(const ServiceOp& op, const ServiceResult& result) {
  if (IsError(result)) return true;
  struct Check {
    const ServiceResult& result;
    bool operator()(const Request& r) const {
      const auto* reply = std::get_if<Reply>(&result);
      return reply != nullptr && ReplyAnswers(r, *reply);
    }
    bool operator()(const WaitOp&) const {
      const auto* reply = std::get_if<Reply>(&result);
      return reply != nullptr && std::holds_alternative<LookupReply>(*reply);
    }
    bool operator()(const GraphOp&) const { return std::holds_alternative<GraphResult>(result); }
    bool operator()(const CreateStreamOp&) const { return std::holds_alternative<StreamResult>(result); }
    bool operator()(const DeleteStreamOp&) const { return std::holds_alternative<StreamResult>(result); }
    bool operator()(const StatsOp&) const { return std::holds_alternative<StatsResult>(result); }
    bool operator()(const PingOp&) const { return std::holds_alternative<PongResult>(result); }
  };
  return std::visit(Check{result}, op);
}

}  // namespace framegraph::core
