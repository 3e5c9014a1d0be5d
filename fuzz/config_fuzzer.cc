// libFuzzer target: framegraphd's configuration (JSON through protobuf's JSON mapping, then
// server::ParseConfig's checks and LimitsFrom). Bad input must be std::invalid_argument, never a
// crash, an abort, or another exception.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "framegraph/server/config.h"
#include "framegraph/server/limits.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string json(reinterpret_cast<const char*>(data), size);
  try {
    const framegraph::config::ServerConfig cfg = framegraph::server::ParseConfig(json);
    (void)framegraph::server::LimitsFrom(cfg);
  } catch (const std::invalid_argument&) {
    // the expected way to refuse
  }
  return 0;
}
