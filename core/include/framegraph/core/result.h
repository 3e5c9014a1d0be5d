#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace framegraph::core {

/// The error classes of framegraph. They mirror tf2's exception classes (docs/tf2_semantics.md,
/// "Error classes") plus the two the service needs on its own.
enum class ErrorCode {
  kLookup,           ///< unknown frame, or a loop in the tree (tf2::LookupException)
  kConnectivity,     ///< frames are in different trees (tf2::ConnectivityException)
  kExtrapolation,    ///< requested time is outside the data (tf2::ExtrapolationException)
  kInvalidArgument,  ///< malformed frame name, non-finite number, bad rotation ...
  kTimeout,          ///< a wait ran out of time (tf2::TimeoutException)
  kParse,            ///< a request could not be understood at all
};

/// Which side of the data an extrapolation error fell on (ROS 2's three subclasses).
enum class ExtrapolationKind { kNone, kPast, kFuture, kNoData };

/// Wire/JSON spelling of the codes: "LOOKUP", "CONNECTIVITY", "EXTRAPOLATION", ...
std::string_view ToString(ErrorCode code);
/// "past", "future", "no_data"; "" for kNone.
std::string_view ToString(ExtrapolationKind kind);

/// An expected runtime failure: a code, tf2's human-readable text, and for extrapolation the side.
struct Error {
  ErrorCode code = ErrorCode::kInvalidArgument;
  std::string message;
  ExtrapolationKind extrapolation = ExtrapolationKind::kNone;

  friend bool operator==(const Error&, const Error&) = default;
};

inline Error InvalidArgument(std::string message) {
  return Error{ErrorCode::kInvalidArgument, std::move(message), ExtrapolationKind::kNone};
}

/// A value or an Error: the one error channel for expected runtime outcomes. (Bugs and broken
/// invariants are FRAMEGRAPH_ASSERT / FRAMEGRAPH_DEMAND, assert.h; setup errors throw.)
/// A small stand-in for C++23 std::expected, which g++ 12 in C++20 mode does not have.
template <typename T>
class [[nodiscard]] Result {
 public:
  // Copyable and movable when T is.
  Result(T value) : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  /// Precondition: ok().
  const T& value() const& { return std::get<0>(state_); }
  T& value() & { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  /// Precondition: !ok().
  const Error& error() const& { return std::get<1>(state_); }
  Error&& error() && { return std::get<1>(std::move(state_)); }

 private:
  std::variant<T, Error> state_;
};

/// Result of an operation that has no value on success.
struct Ok {
  friend bool operator==(const Ok&, const Ok&) = default;
};
using Status = Result<Ok>;

}  // namespace framegraph::core
