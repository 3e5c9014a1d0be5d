#pragma once
// Who wrote a request, under DDS Security, with Cyclone DDS 0.10.2 (issue 14, item 4;
// docs/security.md, "Authorization in the server").
//
// Cyclone 0.10.2 gives a reader no way to read a peer's certificate or subject: neither the
// matched endpoint's QoS nor the DCPSParticipant built-in topic carries it
// (tests/security/request_subject_test.cc checks that). But DDS Security's built-in
// authentication (PKI-DH, spec 9.3.3) binds the participant GUID to the certificate: the first 48
// bits of a secure participant's GUID prefix are the bit 1 and the first 47 bits of SHA-256 over
// the DER encoding of its certificate's subject name. Cyclone's authentication plugin enforces it
// for every remote participant (validate_pdata compares those 6 bytes with the certificate the
// peer proved during the handshake that it holds), and with the governance's
// allow_unauthenticated_participants=false no unauthenticated writer ever matches.
//
// So a server cannot *read* a peer's subject, but it can *recognise* a peer as one of a list of
// subjects it was given: compute each subject's 6 bytes once, and compare the requesting
// participant's GUID prefix with them. A collision needs a certificate issued by the identity CA
// whose subject agrees with a listed one in 47 bits of SHA-256.
//
// Every entity of a participant shares its GUID prefix, so the GUID of a client's reply reader
// (the client id of transport/server_channel.h, which the channel has checked belongs to the
// request's writer) tells the same as the writer's participant GUID.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "framegraph/core/result.h"
#include "framegraph/transport/domain.h"

namespace framegraph::transport {

/// The first 6 bytes of the GUID prefix of a participant authenticated as a subject.
using SubjectPrefix = std::array<std::uint8_t, 6>;

/// The SubjectPrefix of `subject_rfc2253` (e.g. "CN=admin,O=framegraph", as `openssl x509 -noout
/// -subject -nameopt RFC2253` prints it). The attributes are encoded as OpenSSL encodes a
/// certificate request's (UTF8String; PrintableString for C), which is what deploy/security/
/// make-pki.sh's certificates hold. An error (INVALID_ARGUMENT, naming the text) for what it
/// cannot parse: no '=', an empty attribute type, an attribute type OpenSSL does not know,
/// multi-valued RDNs ('+') or hex escapes. Thread-safe.
core::Result<SubjectPrefix> SubjectGuidPrefix(const std::string& subject_rfc2253);

/// The SubjectPrefix of a subject name already DER-encoded (e.g. as a certificate holds it): the
/// bit 1, then the first 47 bits of SHA-256 over `der`. Thread-safe.
SubjectPrefix SubjectGuidPrefixOfDer(std::span<const std::uint8_t> der);

/// Whether a GUID is a secure participant's (or one of its entities'): DDS Security sets the
/// first bit of the prefix; Cyclone 0.10.2 starts every other prefix with its vendor id (0x01),
/// whose first bit is 0. A server uses its own participant's GUID to tell whether DDS Security is
/// in effect, whatever configuration turned it on.
bool IsSecureGuid(const Guid128& guid);

/// A fixed list of subjects, each with its SubjectPrefix computed once, to recognise
/// authenticated participants by their GUID. Copyable and movable; thread-safe for concurrent
/// Find() (immutable after construction).
class SubjectDirectory {
 public:
  SubjectDirectory() = default;
  /// Throws std::invalid_argument, naming the subject, for one SubjectGuidPrefix refuses.
  /// Duplicates are kept once.
  explicit SubjectDirectory(const std::vector<std::string>& subjects_rfc2253);

  /// The subject whose prefix `guid` starts with, or nullptr for none (also for a GUID without
  /// the secure bit). The pointer stays valid as long as this directory.
  const std::string* Find(const Guid128& guid) const;

  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::string subject;
    SubjectPrefix prefix;
  };
  std::vector<Entry> entries_;
};

}  // namespace framegraph::transport
