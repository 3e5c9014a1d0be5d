#pragma once

// DDS domain ids for tests, unique on this machine while the test runs.
//
// Two suites on one machine (two clones' CI, or a developer's ctest beside CI) must never put
// their participants on one domain: a second framegraphd answers the other suite's clients, and
// its publishers feed the other suite's graph. Fixed ids cannot promise that, so every test claims
// its ids here: an exclusive flock(2) on /tmp/framegraph-test-domains/<id>.lock, held until the
// process exits (the kernel releases it even after kill -9, so a crashed test never leaks an id).
// tests/testing/test_domain.sh does the same for shell tests, with the same files, so C++ and
// shell tests exclude each other too.
//
// Thread-safety: TestDomain may be called from any thread.

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace framegraph::testing {

/// The range claimed from. Cyclone's default port mapping puts domain d at UDP 7400 + 250·d, so
/// ids above 232 would not fit in a port; 0-19 are left to people and demos on this machine.
inline constexpr int kFirstTestDomain = 20;
inline constexpr int kLastTestDomain = 229;
inline constexpr const char* kTestDomainLockDir = "/tmp/framegraph-test-domains";

namespace internal {
/// Tries to take `id`; returns the held descriptor or -1.
inline int TryClaimDomain(int id) {
  const std::string path = std::string(kTestDomainLockDir) + "/" + std::to_string(id) + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}
}  // namespace internal

/// The `index`-th domain id of this process (index 0, 1, ... for tests that need several domains,
/// e.g. "a client on a domain with no server"). The first call for an index claims a free id;
/// later calls return the same id. Throws std::runtime_error when every id is taken.
inline int TestDomain(int index = 0) {
  static std::mutex mutex;
  static std::vector<int> claimed;  // claimed[i] = the i-th id; its descriptor stays open
  std::lock_guard lock(mutex);
  if (index < 0) throw std::invalid_argument("TestDomain: negative index");
  while (static_cast<int>(claimed.size()) <= index) {
    ::mkdir(kTestDomainLockDir, 01777);
    ::chmod(kTestDomainLockDir, 01777);  // other users' suites share the directory
    // Start at a pid-derived point so concurrent test processes rarely race for one id.
    const int span = kLastTestDomain - kFirstTestDomain + 1;
    const int start = static_cast<int>(static_cast<unsigned>(::getpid()) % static_cast<unsigned>(span));
    int got = -1;
    for (int k = 0; k < span && got < 0; ++k) {
      const int id = kFirstTestDomain + (start + k) % span;
      if (internal::TryClaimDomain(id) >= 0) got = id;  // the descriptor is deliberately kept
    }
    if (got < 0) throw std::runtime_error("TestDomain: every domain id in the test range is in use");
    claimed.push_back(got);
  }
  return claimed[static_cast<std::size_t>(index)];
}

}  // namespace framegraph::testing
