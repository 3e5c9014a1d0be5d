#include "framegraph/server/authorization.h"

namespace framegraph::server {

std::string SiblingSubject(const std::string& own_subject, const std::string& cn) {
  if (own_subject.rfind("CN=", 0) != 0) return {};
  // The CN's value ends at the first ',' that is not escaped (RFC 2253 writes "\,").
  for (std::size_t i = 3; i < own_subject.size(); ++i) {
    if (own_subject[i] == '\\') {
      ++i;
    } else if (own_subject[i] == ',') {
      return "CN=" + cn + own_subject.substr(i);
    }
  }
  return "CN=" + cn;
}

Authorization::Authorization(const config::Authorization& cfg, bool secure, const std::string& own_subject)
    : enforced_(secure) {
  // A subject derived from the server's own may be one SubjectGuidPrefix cannot encode (e.g. a
  // multi-valued RDN): it is then left out rather than stopping the server.
  auto usable = [](const std::string& s) { return !s.empty() && transport::SubjectGuidPrefix(s).ok(); };
  mutating_list_.assign(cfg.mutating_subjects().begin(), cfg.mutating_subjects().end());
  if (mutating_list_.empty() && secure) {
    defaulted_ = true;
    if (std::string admin = SiblingSubject(own_subject, "admin"); usable(admin)) mutating_list_.push_back(admin);
  }
  mutating_.insert(mutating_list_.begin(), mutating_list_.end());
  std::vector<std::string> known = mutating_list_;
  if (secure) {
    // The make-pki roles of the server's organisation too: a refused `client` is then named.
    for (const char* role : {"server", "client", "publisher", "admin"}) {
      if (std::string s = SiblingSubject(own_subject, role); usable(s)) known.push_back(s);
    }
  }
  // Without security no GUID has the secure bit, so the directory would never match: leave it empty.
  subjects_ = std::make_shared<const transport::SubjectDirectory>(secure ? known : std::vector<std::string>{});
}

std::string Authorization::Describe() const {
  if (!enforced_) {
    return "authorization off (no DDS Security): every client may set transforms and create or delete pose streams";
  }
  if (mutating_list_.empty()) {
    return "authorization on: no subject may set transforms or create or delete pose streams (the server's own "
           "subject is unknown or not of the form CN=...,..., so the default CN=admin of its organisation cannot be "
           "formed; set authorization.mutatingSubjects)";
  }
  std::string list;
  for (const std::string& s : mutating_list_) list += (list.empty() ? "" : "; ") + s;
  const char* source = defaulted_ ? " (the default: authorization.mutatingSubjects is empty)"
                                  : " (authorization.mutatingSubjects)";
  return "authorization on: only " + list + source + " may set transforms and create or delete pose streams";
}

}  // namespace framegraph::server
