#pragma once

#include <functional>
#include <istream>
#include <ostream>

#include "command.h"
#include "framegraph/core/requests.h"
#include "service_flags.h"

namespace framegraph::cli {

/// Answers one request. `batch --local` executes on an in-process graph; the remote batch sends
/// the request to the service and returns its reply.
using RequestExecutor = std::function<core::Reply(const core::Request&)>;

/// The JSON-lines loop of docs/batch.md: for every line of `in` (blank ones included) writes
/// exactly one reply line to `out`, in order, and flushes after each. A line that does not parse
/// gets its error reply without reaching `execute`. Returns false if `out` failed.
bool RunBatchLoop(std::istream& in, std::ostream& out, const RequestExecutor& execute);

/// `framegraph batch [--local] [--cache-time SECONDS]`.
class BatchCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  bool local_ = false;
  double cache_time_s_ = 10.0;
  CLI::Option* cache_time_option_ = nullptr;
  std::string mcap_;  // with --local: the graph starts as this recording
  ServiceFlags flags_{.domain = 0, .cyclone_config = {}, .timeout_s = 5.0};  // without --local
};

}  // namespace framegraph::cli
