#include "framegraph/server/config.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unordered_set>

#include <google/protobuf/util/json_util.h>

#include "framegraph/core/frame_graph.h"

namespace framegraph::server {
namespace {

void CheckName(const std::string& value, const std::string& field) {
  core::Status s = core::ValidateFrameName(value);
  if (!s) throw std::invalid_argument(field + ": " + s.error().message);
}

void CheckFinite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw std::invalid_argument(field + " must be finite");
}

}  // namespace

config::ServerConfig ParseConfig(const std::string& json) {
  config::ServerConfig cfg;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &cfg, options);
  if (!status.ok()) throw std::invalid_argument("config: " + std::string(status.message()));

  if (cfg.has_cache_time_s() && !(cfg.cache_time_s() > 0 && std::isfinite(cfg.cache_time_s()))) {
    throw std::invalid_argument("config: cache_time_s must be a positive number of seconds");
  }
  if (!(cfg.frame_expiry_s() >= 0 && std::isfinite(cfg.frame_expiry_s()))) {
    throw std::invalid_argument("config: frame_expiry_s must be >= 0");
  }
  if (cfg.has_domain_id() && cfg.domain_id() > 232) throw std::invalid_argument("config: domain_id must be <= 232");
  for (int i = 0; i < cfg.static_transforms_size(); ++i) {
    const auto& t = cfg.static_transforms(i);
    const std::string f = "config: static_transforms[" + std::to_string(i) + "]";
    CheckName(t.parent(), f + ".parent");
    CheckName(t.child(), f + ".child");
    CheckFinite(t.translation().x(), f + ".translation.x");
    CheckFinite(t.translation().y(), f + ".translation.y");
    CheckFinite(t.translation().z(), f + ".translation.z");
  }
  if (!cfg.request_dispatch().empty() && cfg.request_dispatch() != "listener" && cfg.request_dispatch() != "waitset") {
    throw std::invalid_argument("config: request_dispatch must be \"listener\" or \"waitset\", got \"" +
                                cfg.request_dispatch() + "\"");
  }
  std::unordered_set<std::string> names;
  for (int i = 0; i < cfg.pose_streams_size(); ++i) {
    const auto& s = cfg.pose_streams(i);
    const std::string f = "config: pose_streams[" + std::to_string(i) + "]";
    if (s.name().empty()) throw std::invalid_argument(f + ".name must not be empty");
    if (!names.insert(s.name()).second) throw std::invalid_argument(f + ".name '" + s.name() + "' is used twice");
    CheckName(s.target(), f + ".target");
    CheckName(s.source(), f + ".source");
    if (!(s.rate_hz() >= 0 && s.rate_hz() <= 1000)) throw std::invalid_argument(f + ".rate_hz must be in [0, 1000]");
  }
  return cfg;
}

config::ServerConfig LoadConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("config: cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return ParseConfig(ss.str());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace framegraph::server
