#pragma once

#include <iosfwd>

#include "service_flags.h"

namespace framegraph::cli {

/// `framegraph batch` without --local: the JSON-lines loop (RunBatchLoop) with every request
/// answered by the service (Client::Execute, the server's core::Execute), formatted by the same
/// FormatReply, so the output equals `batch --local` reply for reply. Sets are acknowledged, so
/// later lines see them. Returns the exit code: 0 at end of input, 1 if the service is unreachable
/// or stdout fails.
int RunRemoteBatch(const ServiceFlags& flags, std::istream& in, std::ostream& out);

}  // namespace framegraph::cli
