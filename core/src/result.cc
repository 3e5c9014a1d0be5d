#include "framegraph/core/result.h"

namespace framegraph::core {

std::string_view ToString(ErrorCode code) {
  switch (code) {
    case ErrorCode::kLookup: return "LOOKUP";
    case ErrorCode::kConnectivity: return "CONNECTIVITY";
    case ErrorCode::kExtrapolation: return "EXTRAPOLATION";
    case ErrorCode::kInvalidArgument: return "INVALID_ARGUMENT";
    case ErrorCode::kTimeout: return "TIMEOUT";
    case ErrorCode::kParse: return "PARSE";
  }
  return "UNKNOWN";
}

std::string_view ToString(ExtrapolationKind kind) {
  switch (kind) {
    case ExtrapolationKind::kNone: return "";
    case ExtrapolationKind::kPast: return "past";
    case ExtrapolationKind::kFuture: return "future";
    case ExtrapolationKind::kNoData: return "no_data";
  }
  return "";
}

}  // namespace framegraph::core
