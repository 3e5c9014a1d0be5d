#pragma once

// The barrier of every Cyclone callback and thread entry in the client library (client-internal).

#include <exception>

#include "framegraph/transport/entity.h"

namespace framegraph::client::internal {

/// Runs `fn`; what it throws is logged as "`what`: ..." and goes no further (a Cyclone listener
/// or the executor's thread must never see an exception).
template <typename Fn>
void Guarded(const char* what, Fn&& fn) noexcept {
  try {
    fn();
  } catch (const std::exception& e) {
    transport::Logger()->error("{}: {}", what, e.what());
  } catch (...) {
    transport::Logger()->error("{}: a non-standard exception", what);
  }
}

}  // namespace framegraph::client::internal
