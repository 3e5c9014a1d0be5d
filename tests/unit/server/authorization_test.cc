// Who may mutate (authorization.h): everybody without DDS Security; with it, the configured
// subjects, or by default the admin identity of the server's own organisation.
#include <string>

#include <gtest/gtest.h>

#include "framegraph/server/authorization.h"

namespace framegraph::server {
namespace {

const std::string kAdmin = "CN=admin,O=framegraph";
const std::string kClient = "CN=client,O=framegraph";

config::Authorization List(std::initializer_list<const char*> subjects) {
  config::Authorization a;
  for (const char* s : subjects) a.add_mutating_subjects(s);
  return a;
}

TEST(AuthorizationTest, WithoutSecurityEverybodyMutates) {
  const Authorization a(List({"CN=admin,O=framegraph"}), /*secure=*/false, "");
  EXPECT_FALSE(a.enforced());
  EXPECT_TRUE(a.MayMutate(nullptr));
  EXPECT_TRUE(a.MayMutate(&kClient));
  EXPECT_EQ(a.subjects()->size(), 0u);  // nothing to recognise
}

TEST(AuthorizationTest, ByDefaultOnlyTheAdminOfTheServersOrganisation) {
  const Authorization a(config::Authorization{}, /*secure=*/true, "CN=server,O=framegraph");
  EXPECT_TRUE(a.enforced());
  EXPECT_TRUE(a.MayMutate(&kAdmin));
  EXPECT_FALSE(a.MayMutate(&kClient));
  EXPECT_FALSE(a.MayMutate(nullptr));
  const std::string foreign_admin = "CN=admin,O=foreign org";
  EXPECT_FALSE(a.MayMutate(&foreign_admin));
  // The four make-pki roles are recognised, so refusals can name them.
  EXPECT_EQ(a.subjects()->size(), 4u);
  EXPECT_NE(a.Describe().find("only CN=admin,O=framegraph (the default"), std::string::npos) << a.Describe();
}

TEST(AuthorizationTest, TheConfiguredListReplacesTheDefault) {
  const Authorization a(List({"CN=client,O=framegraph"}), /*secure=*/true, "CN=server,O=framegraph");
  EXPECT_TRUE(a.MayMutate(&kClient));
  EXPECT_FALSE(a.MayMutate(&kAdmin));
}

TEST(AuthorizationTest, AnUnknownOwnSubjectLetsNobodyMutate) {
  const Authorization a(config::Authorization{}, /*secure=*/true, "");
  EXPECT_FALSE(a.MayMutate(&kAdmin));
  EXPECT_NE(a.Describe().find("no subject may"), std::string::npos);
}

TEST(AuthorizationTest, SiblingSubjectReplacesOnlyTheCn) {
  EXPECT_EQ(SiblingSubject("CN=server,O=framegraph", "admin"), "CN=admin,O=framegraph");
  EXPECT_EQ(SiblingSubject("CN=a\\,b,OU=x,O=y", "admin"), "CN=admin,OU=x,O=y");
  EXPECT_EQ(SiblingSubject("CN=solo", "admin"), "CN=admin");
  EXPECT_EQ(SiblingSubject("O=no cn first", "admin"), "");
}

}  // namespace
}  // namespace framegraph::server
