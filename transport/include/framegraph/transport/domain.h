#pragma once

#include <memory>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "framegraph/transport/entity.h"

namespace framegraph::transport {

/// The loopback rule (docs/conventions.md, "Network: loopback only"): bind to `lo`, no
/// multicast, unicast discovery to 127.0.0.1.
/// MaxAutoParticipantIndex is sized for the load tests (up to ~120 participants per host).
std::string EmbeddedLoopbackConfig();

/// Which Cyclone configuration a process uses:
///  - `config_file` non-empty: that file (a path or file:// URI);
///  - else CYCLONEDDS_URI set in the environment: Cyclone's own reading of it, as users expect;
///  - else the embedded loopback default.
/// The returned string is what dds_create_domain gets (nullptr-equivalent "" means "let Cyclone
/// read CYCLONEDDS_URI").
std::string ResolveConfig(const std::string& config_file);

/// A participant on `domain_id`, with the domain created first from ResolveConfig(config_file)
/// unless it already exists in this process. A domain created here lives until the last
/// participant made through this function is gone (shared, reference-counted). Thread-safe.
/// Throws DdsError.
class Participant {
 public:
  explicit Participant(dds_domainid_t domain_id, const std::string& config_file = {});
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  ~Participant();

  dds_entity_t get() const { return participant_.get(); }
  dds_domainid_t domain_id() const { return domain_id_; }

 private:
  dds_domainid_t domain_id_;
  std::shared_ptr<Entity> domain_;  // before participant_: destroyed after it
  Entity participant_;
};

/// 16-byte GUID as two big-endian halves (the wire's client_hi / client_lo).
struct Guid128 {
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
  friend bool operator==(const Guid128&, const Guid128&) = default;
};
Guid128 ToGuid128(const dds_guid_t& guid);
/// dds_get_guid of an entity. Throws DdsError.
Guid128 EntityGuid(dds_entity_t entity);
std::string ToString(const Guid128& guid);
/// The participants (GUIDs) of the endpoints matched with `endpoint` now: a writer's matched
/// readers when `is_writer`, else a reader's matched writers; each once. One look-up per match:
/// not for hot paths. Throws DdsError.
std::vector<Guid128> MatchedParticipants(dds_entity_t endpoint, bool is_writer);

struct Guid128Hash {
  std::size_t operator()(const Guid128& g) const noexcept {
    return static_cast<std::size_t>(g.hi * 0x9E3779B97F4A7C15ull ^ g.lo);
  }
};

}  // namespace framegraph::transport
