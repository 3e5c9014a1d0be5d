// Issue 14, item 4: what framegraphd's authorization rests on (transport/authenticated_subject.h
// says what and why), checked against live participants with the test PKI: a participant playing
// framegraphd's request side (the `server` identity) identifies which identity wrote each
// request, from the writer's participant GUID alone, with the product's SubjectDirectory.
#include "framegraph/transport/authenticated_subject.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <dds/dds.h>
#include <gtest/gtest.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include "framegraph.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/topics.h"

namespace framegraph::transport {
namespace {

// The GUID prefix bytes of a PEM certificate file's own subject, from its DER as issued (no
// re-encoding from text, unlike SubjectGuidPrefix): the independent side of the comparison.
SubjectPrefix CertificateGuidPrefix(const std::string& pem_path) {
  std::FILE* f = std::fopen(pem_path.c_str(), "r");
  if (f == nullptr) throw std::invalid_argument("cannot open " + pem_path);
  X509* cert = PEM_read_X509(f, nullptr, nullptr, nullptr);
  std::fclose(f);
  if (cert == nullptr) throw std::invalid_argument(pem_path + " holds no PEM certificate");
  unsigned char* der = nullptr;
  const int size = i2d_X509_NAME(X509_get_subject_name(cert), &der);
  X509_free(cert);
  if (size <= 0) throw std::invalid_argument(pem_path + ": cannot DER-encode the subject");
  const SubjectPrefix prefix = SubjectGuidPrefixOfDer({der, static_cast<std::size_t>(size)});
  OPENSSL_free(der);
  return prefix;
}

SubjectPrefix Prefix(const std::string& subject) {
  core::Result<SubjectPrefix> p = SubjectGuidPrefix(subject);
  if (!p) throw std::invalid_argument(p.error().message);
  return *p;
}

// The participant GUID of the writer of a sample `reader` received, or nullopt if that writer is
// no longer matched.
std::optional<dds_guid_t> WriterParticipant(dds_entity_t reader, dds_instance_handle_t publication_handle) {
  dds_builtintopic_endpoint_t* writer = dds_get_matched_publication_data(reader, publication_handle);
  if (writer == nullptr) return std::nullopt;
  const dds_guid_t participant = writer->participant_key;
  dds_builtintopic_free_endpoint(writer);
  return participant;
}

// Which of `subjects` the participant authenticated as, or nullopt: what the server's channel
// does per client (ServerChannel::Options::subjects).
std::optional<std::string> MatchSubject(const dds_guid_t& participant, const std::vector<std::string>& subjects) {
  const SubjectDirectory directory(subjects);  // Find's pointer lives as long as the directory
  const std::string* found = directory.Find(ToGuid128(participant));
  return found != nullptr ? std::optional<std::string>(*found) : std::nullopt;
}

std::string Pki() {
  const char* pki = std::getenv("FRAMEGRAPH_SECURITY_PKI");
  return pki != nullptr ? pki : "";
}

std::string Subject(const std::string& name, const std::string& org = "framegraph") {
  return "CN=" + name + ",O=" + org;
}

const std::vector<std::string> kRoleSubjects = {Subject("server"), Subject("client"), Subject("publisher"),
                                                Subject("admin")};

// `framegraph health` as `identity` (CYCLONEDDS_URI; "" = no security) on `domain`, in the
// background: its pings are the requests the tests look at. Killed by the destructor.
class HealthProbe {
 public:
  HealthProbe(int domain, const std::string& identity) {
    pid_ = fork();
    if (pid_ == 0) {
      if (identity.empty()) {
        unsetenv("CYCLONEDDS_URI");
      } else {
        setenv("CYCLONEDDS_URI", ("file://" + Pki() + "/" + identity + "/cyclonedds.xml").c_str(), 1);
      }
      const std::string d = std::to_string(domain);
      std::freopen("/dev/null", "w", stderr);
      std::freopen("/dev/null", "w", stdout);
      execl(FRAMEGRAPH_CLI, FRAMEGRAPH_CLI, "health", "--domain", d.c_str(), "--timeout", "20",
            static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  HealthProbe(const HealthProbe&) = delete;
  HealthProbe& operator=(const HealthProbe&) = delete;
  ~HealthProbe() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }

 private:
  pid_t pid_ = -1;
};

class RequestSubjectTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (Pki().empty()) GTEST_SKIP() << "FRAMEGRAPH_SECURITY_PKI is not set (ctest's security_pki fixture sets it)";
    domain_ = framegraph::testing::TestDomain();
    participant_ = std::make_unique<transport::Participant>(static_cast<dds_domainid_t>(domain_),
                                                            Pki() + "/main/server/cyclonedds.xml");
    topic_ = transport::CreateTopic(participant_->get(), &framegraph_wire_Request_desc, transport::kRequestTopic);
    // Where a replica's request reader lives (ServerPartition): clients then take this reader
    // for a replica and address their requests (their pings, first) to it.
    const std::string partition = transport::ServerPartition(transport::EntityGuid(participant_->get()));
    subscriber_ = transport::Entity(
        dds_create_subscriber(participant_->get(), transport::Qos().Partition(partition.c_str()).get(), nullptr),
        "dds_create_subscriber(request)");
    reader_ = transport::Entity(
        dds_create_reader(subscriber_.get(), topic_.get(), transport::RequestReaderQos().get(), nullptr),
        "dds_create_reader(request)");
  }

  // The participant GUID of the writer of the next request within `timeout`, or nullopt.
  std::optional<dds_guid_t> NextRequestWriter(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      void* samples[1] = {nullptr};
      dds_sample_info_t info[1];
      const dds_return_t n = dds_take(reader_.get(), samples, info, 1, 1);
      if (n > 0) {
        const bool valid = info[0].valid_data;
        const dds_instance_handle_t writer = info[0].publication_handle;
        dds_return_loan(reader_.get(), samples, n);
        if (!valid) continue;
        return WriterParticipant(reader_.get(), writer);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

  int domain_ = 0;
  std::unique_ptr<transport::Participant> participant_;
  transport::Entity topic_;
  transport::Entity subscriber_;
  transport::Entity reader_;
};

TEST(SubjectGuidPrefixTest, FromTheSubjectTextEqualsFromTheCertificate) {
  if (Pki().empty()) GTEST_SKIP() << "FRAMEGRAPH_SECURITY_PKI is not set";
  for (const char* role : {"server", "client", "publisher", "admin"}) {
    EXPECT_EQ(Prefix(Subject(role)), CertificateGuidPrefix(Pki() + "/main/" + role + "/identity.pem")) << role;
    EXPECT_EQ(Prefix(Subject(role, "foreign org")),
              CertificateGuidPrefix(Pki() + "/foreign/" + role + "/identity.pem"))
        << role;
  }
  // Different subjects, different prefixes (the check has something to tell apart).
  EXPECT_NE(Prefix(Subject("client")), Prefix(Subject("admin")));
  EXPECT_NE(Prefix(Subject("client")), Prefix(Subject("client", "foreign org")));
}

TEST_F(RequestSubjectTest, OwnParticipantGuidCarriesItsSubject) {
  dds_guid_t own;
  ASSERT_EQ(dds_get_guid(participant_->get(), &own), DDS_RETCODE_OK);
  EXPECT_EQ(MatchSubject(own, kRoleSubjects), Subject("server"));
}

TEST_F(RequestSubjectTest, EachRequestWriterIsIdentified) {
  // One probe process after the other: the first request from a participant not seen before is
  // the new probe's (a previous probe's last pings may still arrive, from its own participant).
  std::vector<dds_guid_t> seen;
  auto is_new = [&seen](const dds_guid_t& g) {
    for (const auto& s : seen) {
      if (std::memcmp(s.v, g.v, sizeof g.v) == 0) return false;
    }
    return true;
  };
  for (const char* identity : {"client", "admin", "publisher"}) {
    HealthProbe probe(domain_, std::string("main/") + identity);
    std::optional<dds_guid_t> writer;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      const auto w = NextRequestWriter(std::chrono::seconds(1));
      if (!w) continue;
      // Every request comes from an identity of the PKI, never from an unknown one.
      ASSERT_TRUE(MatchSubject(*w, kRoleSubjects).has_value());
      if (is_new(*w)) {
        writer = w;
        break;
      }
    }
    ASSERT_TRUE(writer.has_value()) << "no request from the " << identity << " identity";
    EXPECT_EQ(MatchSubject(*writer, kRoleSubjects), Subject(identity));
    seen.push_back(*writer);
  }
}

TEST_F(RequestSubjectTest, BuiltinParticipantTopicCarriesNoSubject) {
  // What a server would read if Cyclone exposed the identity: the DCPSParticipant sample of the
  // peer. Printed for the record; asserted only that the GUID route works where this does not.
  HealthProbe probe(domain_, "main/client");
  const auto writer = NextRequestWriter(std::chrono::seconds(20));
  ASSERT_TRUE(writer.has_value());
  transport::Entity builtin(dds_create_reader(participant_->get(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                            "dds_create_reader(DCPSParticipant)");
  bool found = false;
  std::vector<std::string> names;
  for (int attempt = 0; attempt < 200 && !found; ++attempt) {
    void* samples[16] = {nullptr};
    dds_sample_info_t info[16];
    const dds_return_t n = dds_read(builtin.get(), samples, info, 16, 16);
    for (dds_return_t i = 0; i < n; ++i) {
      const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      if (!info[i].valid_data || std::memcmp(p->key.v, writer->v, 12) != 0) continue;
      found = true;
      uint32_t count = 0;
      char** props = nullptr;
      if (dds_qget_propnames(p->qos, &count, &props)) {
        for (uint32_t k = 0; k < count; ++k) {
          names.emplace_back(props[k]);
          dds_free(props[k]);
        }
        dds_free(props);
      }
    }
    if (n > 0) dds_return_loan(builtin.get(), samples, n);
    if (!found) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(found) << "the requesting participant is not in DCPSParticipant";
  std::string listed;
  for (const auto& name : names) listed += " " + name;
  std::printf("DCPSParticipant properties of the client:%s\n", listed.empty() ? " (none)" : listed.c_str());
  for (const auto& name : names) EXPECT_EQ(name.find("dds.cert.sn"), std::string::npos) << "Cyclone exposes it after all";
}

TEST_F(RequestSubjectTest, UnauthenticatedRequestsNeverArrive) {
  HealthProbe probe(domain_, "");  // the embedded loopback config: no security
  EXPECT_FALSE(NextRequestWriter(std::chrono::seconds(4)).has_value());
  HealthProbe foreign(domain_, "foreign/admin");  // authenticated by another CA
  EXPECT_FALSE(NextRequestWriter(std::chrono::seconds(4)).has_value());
}

}  // namespace
}  // namespace framegraph::transport
