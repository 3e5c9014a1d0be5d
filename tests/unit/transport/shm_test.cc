// The server's shared-memory object (transport/shm.h) reserves its whole size when it is created:
// a /dev/shm too small for the segment is refused at start, with a text that says what to change,
// instead of a SIGBUS in the writer at the first page past the filesystem's limit.
#include <fcntl.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/core/str_cat.h"
#include "framegraph/transport/shm.h"

namespace framegraph::transport {
namespace {

using ::testing::HasSubstr;

TEST(ShmSegmentOwnerTest, CheckSegmentFitsNamesBothSizesAndTheSettings) {
  EXPECT_TRUE(CheckSegmentFits("/framegraph.0.x", 1000, 1000).ok());
  EXPECT_TRUE(CheckSegmentFits("/framegraph.0.x", 0, 0).ok());
  // The default segment (1024 frames x 1024 samples) against Docker's and Podman's 64 MiB.
  const core::Status s = CheckSegmentFits("/framegraph.0.x", 88'000'000, 64ULL << 20);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_THAT(s.error().message, HasSubstr("/framegraph.0.x needs 83.9 MiB (88000000 bytes)"));
  EXPECT_THAT(s.error().message, HasSubstr("has 64.0 MiB free"));
  EXPECT_THAT(s.error().message, HasSubstr("sharedMemory.maxFrames"));
  EXPECT_THAT(s.error().message, HasSubstr("sharedMemory.history"));
  EXPECT_THAT(s.error().message, HasSubstr("--shm-size"));
  EXPECT_FALSE(CheckSegmentFits("/framegraph.0.x", 1001, 1000).ok());
}

TEST(ShmSegmentOwnerTest, ReservesTheWholeSegmentSoItsPagesAreTaken) {
  ShmSegmentOwner::Options o;
  o.name = core::StrCat("/framegraph-shmtest.", std::to_string(getpid()));
  o.bytes = 8U << 20;
  o.beat_wait = std::chrono::milliseconds(0);
  auto owner = ShmSegmentOwner::Create(o);
  ASSERT_TRUE(owner.ok()) << owner.error().message;
  const int fd = shm_open(o.name.c_str(), O_RDONLY, 0);
  ASSERT_GE(fd, 0);
  struct stat st{};
  ASSERT_EQ(fstat(fd, &st), 0);
  close(fd);
  EXPECT_EQ(static_cast<std::size_t>(st.st_size), o.bytes);
  // Sparse (ftruncate alone): 0 blocks. Reserved: every byte (st_blocks counts 512-byte units).
  EXPECT_GE(static_cast<std::size_t>(st.st_blocks) * 512, o.bytes);
}

/// In a child process with a private mount namespace and a 1 MiB tmpfs on /dev/shm: the outcome of
/// creating a segment of `bytes` there ("ok" or the error text). Exit 77 if namespaces are not
/// allowed (not root), which the test skips on.
int CreateInSmallShm(std::size_t bytes, std::string* outcome) {
  int fds[2];
  if (pipe(fds) != 0) return -1;
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    close(fds[0]);
    if (unshare(CLONE_NEWNS) != 0) _exit(77);
    // Private propagation first, so the tmpfs below stays in this namespace.
    if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) _exit(77);
    if (mount("framegraph-test", "/dev/shm", "tmpfs", MS_NOSUID | MS_NODEV, "size=1m") != 0) _exit(77);
    ShmSegmentOwner::Options o;
    o.name = core::StrCat("/framegraph-small.", std::to_string(getpid()));
    o.bytes = bytes;
    o.beat_wait = std::chrono::milliseconds(0);
    auto owner = ShmSegmentOwner::Create(o);
    std::string text = owner.ok() ? std::string("ok") : owner.error().message;
    if (owner.ok()) {
      // Touch every page: without the reservation this is where a SIGBUS would come.
      auto* p = static_cast<volatile char*>((*owner)->data());
      for (std::size_t i = 0; i < bytes; i += 4096) p[i] = 1;
    }
    const ssize_t n = write(fds[1], text.data(), text.size());
    _exit(n == static_cast<ssize_t>(text.size()) ? 0 : 1);
  }
  close(fds[1]);
  outcome->clear();
  char buf[1024];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) outcome->append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ShmSegmentOwnerTest, ATooSmallDevShmIsRefusedAtCreationNotBySigbusLater) {
  std::string outcome;
  int rc = CreateInSmallShm(512U << 10, &outcome);
  if (rc == 77) GTEST_SKIP() << "needs a private mount namespace (root): unshare -m";
  ASSERT_EQ(rc, 0) << outcome;
  EXPECT_EQ(outcome, "ok");  // half the filesystem fits, every page touched

  rc = CreateInSmallShm(4U << 20, &outcome);
  ASSERT_EQ(rc, 0) << "the child died (" << rc << ", 128 + 7 is SIGBUS): " << outcome;
  EXPECT_THAT(outcome, HasSubstr("needs 4.0 MiB (4194304 bytes)"));
  EXPECT_THAT(outcome, HasSubstr("1.0 MiB free"));
  EXPECT_THAT(outcome, HasSubstr("sharedMemory.maxFrames"));
}

}  // namespace
}  // namespace framegraph::transport
