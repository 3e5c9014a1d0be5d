#include "framegraph/core/assert.h"

#include <cstdio>
#include <cstdlib>

namespace framegraph::core::internal {

void AssertionFailed(const char* kind, const char* condition, const char* file, int line) noexcept {
  // The one place the core writes to a stream: the process is about to abort, and the reason must
  // reach whoever reads its stderr. fprintf to an unbuffered stderr does not allocate.
  std::fprintf(stderr, "framegraph: %s failed: %s at %s:%d\n", kind, condition, file, line);
  std::abort();
}

}  // namespace framegraph::core::internal
