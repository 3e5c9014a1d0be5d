#include "framegraph/transport/domain.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>

namespace framegraph::transport {

std::string EmbeddedLoopbackConfig() {
  return "<CycloneDDS><Domain id=\"any\">"
         "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
         "<AllowMulticast>false</AllowMulticast></General>"
         "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
         "<MaxAutoParticipantIndex>160</MaxAutoParticipantIndex>"
         "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
         "</Domain></CycloneDDS>";
}

std::string ResolveConfig(const std::string& config_file) {
  if (!config_file.empty()) {
    if (config_file.rfind("file://", 0) == 0 || config_file.front() == '<') return config_file;
    return "file://" + config_file;
  }
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri != nullptr && *uri != '\0') return {};  // Cyclone reads CYCLONEDDS_URI itself
  return EmbeddedLoopbackConfig();
}

namespace {
// Domains this process created, by id. A Cyclone domain id can exist once per process, and
// several participants (e.g. many clients in one load-test process) share it. Weak references:
// the domain goes when its last Participant does.
std::mutex g_domains_mutex;
std::map<dds_domainid_t, std::weak_ptr<Entity>> g_domains;
}  // namespace

Participant::Participant(dds_domainid_t domain_id, const std::string& config_file) : domain_id_(domain_id) {
  {
    std::lock_guard lock(g_domains_mutex);
    auto& slot = g_domains[domain_id];
    domain_ = slot.lock();
    if (!domain_) {
      const std::string config = ResolveConfig(config_file);
      if (!config.empty()) {
        const dds_entity_t d = dds_create_domain(domain_id, config.c_str());
        // PRECONDITION_NOT_MET: it already exists (made by someone else in this process).
        if (d != DDS_RETCODE_PRECONDITION_NOT_MET) {
          domain_ = std::make_shared<Entity>(d, "dds_create_domain");
          slot = domain_;
        }
      }
    }
  }
  participant_ = Entity(dds_create_participant(domain_id, nullptr, nullptr), "dds_create_participant");
}

Participant::~Participant() {
  participant_.reset();
  std::lock_guard lock(g_domains_mutex);
  domain_.reset();
}

Guid128 ToGuid128(const dds_guid_t& guid) {
  Guid128 g;
  for (int i = 0; i < 8; ++i) g.hi = (g.hi << 8) | guid.v[i];
  for (int i = 8; i < 16; ++i) g.lo = (g.lo << 8) | guid.v[i];
  return g;
}

Guid128 EntityGuid(dds_entity_t entity) {
  dds_guid_t guid;
  CheckDds(dds_get_guid(entity, &guid), "dds_get_guid");
  return ToGuid128(guid);
}

std::string ToString(const Guid128& guid) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(guid.hi),
                static_cast<unsigned long long>(guid.lo));
  return buf;
}

std::vector<Guid128> MatchedParticipants(dds_entity_t endpoint, bool is_writer) {
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    const dds_return_t n =
        is_writer ? dds_get_matched_subscriptions(endpoint, handles.data(), handles.size())
                  : dds_get_matched_publications(endpoint, handles.data(), handles.size());
    CheckDds(n, "dds_get_matched_endpoints");
    const bool complete = static_cast<std::size_t>(n) <= handles.size();
    handles.resize(static_cast<std::size_t>(n));
    if (complete) break;  // else more matched than room: again, with room for all
  }
  std::vector<Guid128> out;
  for (const dds_instance_handle_t h : handles) {
    dds_builtintopic_endpoint_t* ep = is_writer ? dds_get_matched_subscription_data(endpoint, h)
                                                : dds_get_matched_publication_data(endpoint, h);
    if (ep == nullptr) continue;  // unmatched meanwhile
    const Guid128 participant = ToGuid128(ep->participant_key);
    dds_builtintopic_free_endpoint(ep);
    if (std::find(out.begin(), out.end(), participant) == out.end()) out.push_back(participant);
  }
  return out;
}

}  // namespace framegraph::transport
