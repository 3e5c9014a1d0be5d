#pragma once
// Research prototype for issue 14, item 4 (server-side authorization of mutating requests): how
// framegraphd can learn which authenticated identity wrote a request, with Cyclone DDS 0.10.2.
//
// What Cyclone 0.10.2 offers, checked here:
//  - A request sample's dds_sample_info_t::publication_handle names the writer. For it,
//    dds_get_matched_publication_data(reader, handle) returns the writer's participant GUID
//    (dds_builtintopic_endpoint_t::participant_key).
//  - Neither that endpoint's QoS nor the DCPSParticipant built-in topic carries the peer's
//    certificate or subject (the identity token dds.cert.sn travels in SPDP but Cyclone does not
//    put it in the built-in topic's QoS; request_subject_test.cc prints what is there).
//  - But DDS Security's built-in authentication (PKI-DH, spec 9.3.3) binds the participant GUID to
//    the certificate: the first 48 bits of a secure participant's GUID prefix are the bit 1 and
//    the first 47 bits of SHA-256 over the DER encoding of its certificate's subject name.
//    Cyclone's authentication plugin enforces it on the remote side (validate_pdata compares the
//    6 bytes with the certificate the peer proved it holds during the handshake), and with
//    allow_unauthenticated_participants=false no unauthenticated writer ever matches.
// So the server cannot read a peer's subject, but it can check a peer against a configured list
// of subjects: compute each subject's 6-byte prefix once, and compare the requesting writer's
// participant GUID with them. A collision needs a certificate, issued by the identity CA, whose
// subject agrees with an allowed one in 47 bits of SHA-256.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <dds/dds.h>

namespace framegraph::security_research {

/// The 6 GUID-prefix bytes a participant authenticated as `subject_rfc2253` (e.g.
/// "CN=admin,O=framegraph", as `openssl x509 -noout -subject -nameopt RFC2253` prints it) has.
/// The subject's attributes are encoded as OpenSSL encodes a certificate request's (UTF8String,
/// PrintableString for C), which is what make-pki.sh's certificates hold. Throws
/// std::invalid_argument for a subject it cannot parse.
std::array<std::uint8_t, 6> SubjectGuidPrefix(const std::string& subject_rfc2253);

/// The same from a PEM certificate file's own subject (DER as issued, no re-encoding).
std::array<std::uint8_t, 6> CertificateGuidPrefix(const std::string& pem_path);

/// The participant GUID of the writer of a sample `reader` received (info.publication_handle), or
/// nullopt if that writer is no longer matched.
std::optional<dds_guid_t> WriterParticipant(dds_entity_t reader, dds_instance_handle_t publication_handle);

/// Which of `subjects` the participant `participant` authenticated as, or nullopt for none.
/// (What a server would call per request, with the prefixes computed once.)
std::optional<std::string> MatchSubject(const dds_guid_t& participant, const std::vector<std::string>& subjects);

}  // namespace framegraph::security_research
