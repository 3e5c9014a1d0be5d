#include "framegraph/transport/authenticated_subject.h"

#include <algorithm>
#include <cctype>
#include <memory>
#include <stdexcept>
#include <utility>

#include <openssl/sha.h>
#include <openssl/x509.h>

namespace framegraph::transport {
namespace {

struct X509NameFree {
  void operator()(X509_NAME* n) const { X509_NAME_free(n); }
};

using Rdn = std::pair<std::string, std::string>;
using Rdns = std::vector<Rdn>;

// RFC 2253 "CN=a,O=b" → its attribute/value pairs in DER order (RFC 2253 writes the last RDN
// first). Single-character backslash escapes are undone; multi-valued RDNs ('+') and hex escapes
// are refused (make-pki.sh never makes them, and a wrong guess would silently never match).
core::Result<Rdns> ParseRfc2253(const std::string& text) {
  Rdns rdns;
  std::string type, value;
  bool in_value = false;
  auto bad = [&text](const std::string& why) {
    return core::InvalidArgument("subject '" + text + "': " + why + " (expected RFC 2253, e.g. CN=admin,O=framegraph)");
  };
  auto finish = [&]() -> bool {
    if (!in_value || type.empty()) return false;
    // Appended in text order and reversed once at the end: an insert at the front made g++ 12's
    // Release build (-O3) raise a false -Wnull-dereference inside libstdc++.
    rdns.push_back(Rdn{type, value});
    type.clear();
    value.clear();
    in_value = false;
    return true;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (!in_value) {
      if (c == '=') {
        in_value = true;
      } else if (c == ',' || c == '+' || c == '\\') {
        return bad(std::string("'") + c + "' in an attribute type");
      } else {
        type += c;
      }
    } else if (c == '\\') {
      if (i + 1 >= text.size()) return bad("dangling '\\'");
      const char e = text[++i];
      if (std::isxdigit(static_cast<unsigned char>(e)) != 0) return bad("hex escapes are not supported");
      value += e;
    } else if (c == '+') {
      return bad("multi-valued RDNs are not supported");
    } else if (c == ',') {
      if (!finish()) return bad("an attribute without a type or '='");
    } else {
      value += c;
    }
  }
  if (!finish()) return bad("an attribute without a type or '='");
  std::reverse(rdns.begin(), rdns.end());
  return rdns;
}

}  // namespace

SubjectPrefix SubjectGuidPrefixOfDer(std::span<const std::uint8_t> der) {
  // PKI-DH's bytes: the hash shifted right by one with the top bit set.
  unsigned char hash[SHA256_DIGEST_LENGTH];
  SHA256(der.data(), der.size(), hash);
  SubjectPrefix prefix{};
  std::uint8_t carry = 0x80;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    prefix[i] = static_cast<std::uint8_t>(carry | (hash[i] >> 1));
    carry = static_cast<std::uint8_t>(hash[i] << 7);
  }
  return prefix;
}

core::Result<SubjectPrefix> SubjectGuidPrefix(const std::string& subject_rfc2253) {
  core::Result<Rdns> rdns = ParseRfc2253(subject_rfc2253);
  if (!rdns) return std::move(rdns).error();
  std::unique_ptr<X509_NAME, X509NameFree> name(X509_NAME_new());
  if (!name) return core::InvalidArgument("out of memory for subject '" + subject_rfc2253 + "'");
  for (const auto& [type, value] : *rdns) {
    // MBSTRING_UTF8 lets OpenSSL pick each attribute's string type from its table (C is a
    // PrintableString, the others UTF8String under the default mask): what `openssl req` does.
    if (X509_NAME_add_entry_by_txt(name.get(), type.c_str(), MBSTRING_UTF8,
                                   reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1, 0) != 1) {
      return core::InvalidArgument("subject '" + subject_rfc2253 + "': unknown attribute type '" + type +
                                   "' or a value it does not allow");
    }
  }
  unsigned char* der = nullptr;
  const int size = i2d_X509_NAME(name.get(), &der);
  if (size <= 0) return core::InvalidArgument("subject '" + subject_rfc2253 + "' cannot be DER-encoded");
  const SubjectPrefix prefix = SubjectGuidPrefixOfDer({der, static_cast<std::size_t>(size)});
  OPENSSL_free(der);
  return prefix;
}

bool IsSecureGuid(const Guid128& guid) { return (guid.hi >> 63) != 0; }

SubjectDirectory::SubjectDirectory(const std::vector<std::string>& subjects_rfc2253) {
  for (const std::string& subject : subjects_rfc2253) {
    core::Result<SubjectPrefix> prefix = SubjectGuidPrefix(subject);
    if (!prefix) throw std::invalid_argument(prefix.error().message);
    const bool known = std::any_of(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.subject == subject; });
    if (!known) entries_.push_back(Entry{subject, *prefix});
  }
}

const std::string* SubjectDirectory::Find(const Guid128& guid) const {
  if (!IsSecureGuid(guid)) return nullptr;
  // The first 6 bytes of the big-endian GUID (domain.h's Guid128) are the top 48 bits of hi.
  SubjectPrefix have;
  for (std::size_t i = 0; i < have.size(); ++i) have[i] = static_cast<std::uint8_t>(guid.hi >> (56 - 8 * i));
  for (const Entry& e : entries_) {
    if (e.prefix == have) return &e.subject;
  }
  return nullptr;
}

}  // namespace framegraph::transport
