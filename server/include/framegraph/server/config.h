#pragma once

#include <string>

#include "framegraph/config.pb.h"

namespace framegraph::server {

/// Parses a ServerConfig from JSON text through protobuf's JSON mapping, then checks values the
/// schema cannot (frame names, rates, durations). Throws std::invalid_argument whose message
/// names the offending field (unknown fields are errors).
config::ServerConfig ParseConfig(const std::string& json);
/// Reads and parses `path`. Throws std::invalid_argument (also when the file cannot be read).
config::ServerConfig LoadConfigFile(const std::string& path);

}  // namespace framegraph::server
