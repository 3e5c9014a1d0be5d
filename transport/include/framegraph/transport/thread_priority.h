#pragma once

// Lowering one thread's CPU priority, for the server's background threads (the reply channel's
// decoder, the work queue's workers): their work then yields the CPU to the receive thread.

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace framegraph::transport {

/// Sets the calling thread's nice value (0 to 19; 0 leaves it as it is). Per thread on Linux, where
/// a thread is a task: setpriority(PRIO_PROCESS, 0) would do the same, but naming the thread's id
/// makes that explicit. Returns false if the kernel refused.
inline bool SetThisThreadNice(int nice) {
  if (nice <= 0) return true;
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  return ::setpriority(PRIO_PROCESS, tid, nice) == 0;
}

}  // namespace framegraph::transport
