#pragma once

#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "framegraph/config.pb.h"
#include "framegraph/transport/authenticated_subject.h"

namespace framegraph::server {

/// Who may change the graph and the pose streams over the request channel: set, create_stream,
/// delete_stream (issue 14, item 4; docs/security.md, "Authorization in the server").
///
/// - Without DDS Security, everybody, as before: no participant is authenticated, so there is
///   nobody to tell apart, and a list would only give a false sense of safety.
/// - With DDS Security, the subjects of the config's authorization.mutatingSubjects. When that
///   list is empty, only the `admin` identity of the server's own organisation: the server's own
///   subject with CN=admin (deploy/security/make-pki.sh's `admin` role, "CN=admin,O=framegraph").
///   Why admin only: `client` and `publisher` identities must send requests (lookups, health),
///   so DDS permissions cannot keep them from sending a set; a read-only identity that can
///   re-parent frames or delete another client's pose stream is what issue 14 set out to stop.
///   Publishers put transforms in through the transform topics, which DDS permissions govern.
///   Failing closed keeps a forgotten list from opening the graph to every identity of the CA.
///
/// The server recognises a requesting participant's subject from its GUID
/// (transport/authenticated_subject.h), so it can only recognise subjects it was given: the
/// mutating ones and, to name them in refusals, the four make-pki roles of its organisation.
///
/// Immutable after construction: thread-safe. Copyable.
class Authorization {
 public:
  /// `secure`: whether DDS Security is in effect for the server's participant
  /// (transport::IsSecureGuid of its GUID). `own_subject`: the RFC 2253 subject of its identity
  /// certificate, "" when unknown. Throws std::invalid_argument for a configured subject that
  /// cannot be parsed (ParseConfig has refused those already).
  Authorization(const config::Authorization& cfg, bool secure, const std::string& own_subject);

  /// Whether authorization applies at all (DDS Security is in effect).
  bool enforced() const { return enforced_; }
  /// The subjects the request channel recognises participants as (ServerChannel::Options).
  std::shared_ptr<const transport::SubjectDirectory> subjects() const { return subjects_; }
  /// Whether a caller whose recognised subject is `subject` (nullptr: none) may mutate.
  bool MayMutate(const std::string* subject) const {
    return !enforced_ || (subject != nullptr && mutating_.count(*subject) != 0);
  }
  /// Who may mutate, for the start-up log.
  std::string Describe() const;

 private:
  bool enforced_ = false;
  bool defaulted_ = false;  // the list was empty: the default admin subject applies
  std::vector<std::string> mutating_list_;
  std::unordered_set<std::string> mutating_;
  std::shared_ptr<const transport::SubjectDirectory> subjects_;
};

/// The subject `own_subject` would have with its CN replaced by `cn` ("CN=server,O=framegraph",
/// "admin" → "CN=admin,O=framegraph"), or "" when it does not start with a CN.
std::string SiblingSubject(const std::string& own_subject, const std::string& cn);

}  // namespace framegraph::server
