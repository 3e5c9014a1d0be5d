#include "authenticated_subject.h"

#include <cctype>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include <openssl/pem.h>
#include <openssl/sha.h>
#include <openssl/x509.h>

namespace framegraph::security_research {
namespace {

struct X509NameFree {
  void operator()(X509_NAME* n) const { X509_NAME_free(n); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};

// The GUID-prefix bytes of DDS Security's PKI-DH for a DER subject name: bit 1, then the first 47
// bits of SHA-256(subject), i.e. the hash shifted right by one with the top bit set.
std::array<std::uint8_t, 6> PrefixOfDer(const X509_NAME* name) {
  unsigned char* der = nullptr;
  const int size = i2d_X509_NAME(name, &der);
  if (size <= 0) throw std::invalid_argument("cannot DER-encode the subject name");
  unsigned char hash[SHA256_DIGEST_LENGTH];
  SHA256(der, static_cast<std::size_t>(size), hash);
  OPENSSL_free(der);
  std::array<std::uint8_t, 6> prefix{};
  std::uint8_t carry = 0x80;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    prefix[i] = static_cast<std::uint8_t>(carry | (hash[i] >> 1));
    carry = static_cast<std::uint8_t>(hash[i] << 7);
  }
  return prefix;
}

// RFC 2253 "CN=a,O=b" → its attribute/value pairs, first RDN of the DER first (RFC 2253 writes the
// last one first). Backslash escapes of single characters are undone; multi-valued RDNs ('+') and
// hex escapes are refused (make-pki.sh never makes them).
std::vector<std::pair<std::string, std::string>> ParseRfc2253(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> rdns;
  std::string type, value;
  bool in_value = false;
  auto finish = [&] {
    if (!in_value || type.empty()) throw std::invalid_argument("not an RFC 2253 subject: '" + text + "'");
    rdns.emplace(rdns.begin(), type, value);
    type.clear();
    value.clear();
    in_value = false;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (!in_value) {
      if (c == '=') {
        in_value = true;
      } else {
        type += c;
      }
    } else if (c == '\\') {
      if (i + 1 >= text.size()) throw std::invalid_argument("dangling '\\' in '" + text + "'");
      const char e = text[++i];
      if (std::isxdigit(static_cast<unsigned char>(e)) != 0) {
        throw std::invalid_argument("hex escapes are not supported: '" + text + "'");
      }
      value += e;
    } else if (c == '+') {
      throw std::invalid_argument("multi-valued RDNs are not supported: '" + text + "'");
    } else if (c == ',') {
      finish();
    } else {
      value += c;
    }
  }
  finish();
  return rdns;
}

}  // namespace

std::array<std::uint8_t, 6> SubjectGuidPrefix(const std::string& subject_rfc2253) {
  std::unique_ptr<X509_NAME, X509NameFree> name(X509_NAME_new());
  for (const auto& [type, value] : ParseRfc2253(subject_rfc2253)) {
    // MBSTRING_UTF8 lets OpenSSL pick each attribute's string type from its table (C is a
    // PrintableString, the others UTF8String under the default mask): what `openssl req` does.
    if (X509_NAME_add_entry_by_txt(name.get(), type.c_str(), MBSTRING_UTF8,
                                   reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1, 0) != 1) {
      throw std::invalid_argument("unknown attribute type '" + type + "' in '" + subject_rfc2253 + "'");
    }
  }
  return PrefixOfDer(name.get());
}

std::array<std::uint8_t, 6> CertificateGuidPrefix(const std::string& pem_path) {
  std::FILE* f = std::fopen(pem_path.c_str(), "r");
  if (f == nullptr) throw std::invalid_argument("cannot open " + pem_path);
  std::unique_ptr<X509, X509Free> cert(PEM_read_X509(f, nullptr, nullptr, nullptr));
  std::fclose(f);
  if (!cert) throw std::invalid_argument(pem_path + " holds no PEM certificate");
  return PrefixOfDer(X509_get_subject_name(cert.get()));
}

std::optional<dds_guid_t> WriterParticipant(dds_entity_t reader, dds_instance_handle_t publication_handle) {
  dds_builtintopic_endpoint_t* writer = dds_get_matched_publication_data(reader, publication_handle);
  if (writer == nullptr) return std::nullopt;
  const dds_guid_t participant = writer->participant_key;
  dds_builtintopic_free_endpoint(writer);
  return participant;
}

std::optional<std::string> MatchSubject(const dds_guid_t& participant, const std::vector<std::string>& subjects) {
  for (const std::string& subject : subjects) {
    const std::array<std::uint8_t, 6> prefix = SubjectGuidPrefix(subject);
    bool same = true;
    for (std::size_t i = 0; i < prefix.size(); ++i) same = same && participant.v[i] == prefix[i];
    if (same) return subject;
  }
  return std::nullopt;
}

}  // namespace framegraph::security_research
