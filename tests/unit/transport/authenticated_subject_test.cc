// Recognising an authenticated participant's subject from its GUID (authenticated_subject.h).
// The known answer is Cyclone's own: a participant created with deploy/security/make-pki.sh's
// `server` identity (CN=server,O=framegraph) got the GUID prefix cbf12f8e498f..., whatever its key
// (the subject alone determines the 6 bytes). tests/security/request_subject_test.cc checks the
// same against live participants of every role.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/transport/authenticated_subject.h"

namespace framegraph::transport {
namespace {

TEST(SubjectGuidPrefixTest, MatchesWhatCycloneDerivesFromTheCertificate) {
  const core::Result<SubjectPrefix> server = SubjectGuidPrefix("CN=server,O=framegraph");
  ASSERT_TRUE(server.ok()) << server.error().message;
  EXPECT_EQ(*server, (SubjectPrefix{0xcb, 0xf1, 0x2f, 0x8e, 0x49, 0x8f}));
  // The secure bit is always set; other subjects, other bytes.
  const core::Result<SubjectPrefix> client = SubjectGuidPrefix("CN=client,O=framegraph");
  ASSERT_TRUE(client.ok());
  EXPECT_EQ((*client)[0] & 0x80, 0x80);
  EXPECT_NE(*client, *server);
  EXPECT_NE(*SubjectGuidPrefix("CN=client,O=foreign org"), *client);
  // RFC 2253's order is the reverse of the DER's: the same attributes swapped are another name.
  EXPECT_NE(*SubjectGuidPrefix("O=framegraph,CN=server"), *server);
  // An escaped comma is part of the value, not a separator.
  EXPECT_TRUE(SubjectGuidPrefix("CN=a\\,b,O=c").ok());
}

TEST(SubjectGuidPrefixTest, RefusesWhatItCannotEncode) {
  for (const char* bad : {"", "admin", "=x", "CN=a,", "CN=a+OU=b,O=c", "CN=\\41", "CN=a\\", "NOTATYPE=x"}) {
    const core::Result<SubjectPrefix> r = SubjectGuidPrefix(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().code, core::ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find(std::string("'") + bad + "'"), std::string::npos) << r.error().message;
  }
}

Guid128 GuidWithPrefix(const SubjectPrefix& p, std::uint64_t rest = 0x1234) {
  Guid128 g;
  for (std::uint8_t b : p) g.hi = (g.hi << 8) | b;
  g.hi = (g.hi << 16) | (rest & 0xffff);
  g.lo = rest;
  return g;
}

TEST(SubjectDirectoryTest, FindsTheSubjectAGuidStartsWith) {
  const SubjectDirectory dir({"CN=admin,O=framegraph", "CN=client,O=framegraph", "CN=admin,O=framegraph"});
  EXPECT_EQ(dir.size(), 2u);  // the duplicate once
  const std::string* admin = dir.Find(GuidWithPrefix(*SubjectGuidPrefix("CN=admin,O=framegraph")));
  ASSERT_NE(admin, nullptr);
  EXPECT_EQ(*admin, "CN=admin,O=framegraph");
  const std::string* client = dir.Find(GuidWithPrefix(*SubjectGuidPrefix("CN=client,O=framegraph"), 99));
  ASSERT_NE(client, nullptr);
  EXPECT_EQ(*client, "CN=client,O=framegraph");
  // Not listed, or not a secure GUID at all (Cyclone's unsecured prefixes start 01 10).
  EXPECT_EQ(dir.Find(GuidWithPrefix(*SubjectGuidPrefix("CN=publisher,O=framegraph"))), nullptr);
  EXPECT_EQ(dir.Find(Guid128{0x011070010a736610ull, 1}), nullptr);
  EXPECT_FALSE(IsSecureGuid(Guid128{0x011070010a736610ull, 1}));
  EXPECT_TRUE(IsSecureGuid(GuidWithPrefix(*SubjectGuidPrefix("CN=x"))));
  EXPECT_THROW(SubjectDirectory({"CN=ok", "not a subject"}), std::invalid_argument);
}

}  // namespace
}  // namespace framegraph::transport
