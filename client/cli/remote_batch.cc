#include "remote_batch.h"

#include <iostream>

#include "batch_command.h"

namespace framegraph::cli {

int RunRemoteBatch(const ServiceFlags& flags, std::istream& in, std::ostream& out) {
  std::unique_ptr<client::Client> client = ConnectToServer(flags, "batch");
  if (client == nullptr) return 1;
  const auto timeout = flags.timeout();
  // One round trip per line, in order: a request may depend on the set acknowledged just before
  // it, and an interactive user gets each reply as soon as the line is typed.
  const bool ok = RunBatchLoop(in, out, [&](const core::Request& request) { return client->Execute(request, timeout); });
  if (!ok) {
    std::cerr << "framegraph batch: cannot write to stdout\n";
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
