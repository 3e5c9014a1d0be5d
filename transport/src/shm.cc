#include "framegraph/transport/shm.h"

#include <fcntl.h>
#include <grp.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <thread>
#include <utility>
#include <vector>

#include "framegraph/core/segment.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::transport {
namespace {

core::Error Failed(std::string_view what, const std::string& name, int err) {
  return core::InvalidArgument(core::StrCat("shared memory ", name, ": ", what, ": ", std::strerror(err)));
}

/// Whether an object of that name is a live server's segment: a valid header saying live, whose
/// heartbeat moves within `beat_wait` (a killed server's stays where it stopped).
bool IsLive(const std::string& name, std::chrono::milliseconds beat_wait) {
  core::Result<ShmMapping> m = ShmMapping::Open(name);
  if (!m) return false;
  core::Result<core::SegmentView> v = core::SegmentView::Open(m->data(), m->size());
  if (!v || v->state() != core::SegmentState::kLive) return false;
  const std::int64_t first = v->heartbeat_ns();
  std::this_thread::sleep_for(beat_wait);
  return v->state() == core::SegmentState::kLive && v->heartbeat_ns() != first;
}

std::string MiB(std::uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f MiB", static_cast<double>(bytes) / (1024.0 * 1024.0));
  return text;
}

/// Free bytes of the filesystem holding `fd` (for an unprivileged writer: f_bavail), or -1.
std::int64_t FreeBytes(int fd) {
  struct statvfs vfs{};
  if (fstatvfs(fd, &vfs) != 0) return -1;
  return static_cast<std::int64_t>(vfs.f_bavail) * static_cast<std::int64_t>(vfs.f_frsize);
}

/// Takes `bytes` of the filesystem for `fd` (posix_fallocate), or, where the filesystem cannot
/// reserve (EOPNOTSUPP, EINVAL), sizes the object sparse after checking the free space. The
/// error names the step that failed, or is CheckSegmentFits's when the room is short.
core::Status Reserve(int fd, const std::string& name, std::size_t bytes) {
  int rc = 0;
  do {
    rc = posix_fallocate(fd, 0, static_cast<off_t>(bytes));  // returns the error; errno is not set
  } while (rc == EINTR);
  if (rc == 0) return core::Ok{};
  if (rc == ENOSPC) {
    const std::int64_t free_bytes = FreeBytes(fd);
    if (free_bytes >= 0) {
      // The object's own partial reservation, if any, is freed when the caller unlinks it.
      core::Status fits = CheckSegmentFits(name, bytes, static_cast<std::uint64_t>(free_bytes));
      if (!fits.ok()) return fits;
    }
    return Failed(core::StrCat("posix_fallocate ", MiB(bytes)), name, rc);
  }
  if (rc != EOPNOTSUPP && rc != EINVAL) return Failed("posix_fallocate", name, rc);
  // No reservation on this filesystem: at least refuse a segment that cannot fit now.
  if (const std::int64_t free_bytes = FreeBytes(fd); free_bytes >= 0) {
    core::Status fits = CheckSegmentFits(name, bytes, static_cast<std::uint64_t>(free_bytes));
    if (!fits.ok()) return fits;
  }
  if (ftruncate(fd, static_cast<off_t>(bytes)) != 0) return Failed("ftruncate", name, errno);
  return core::Ok{};
}

}  // namespace

core::Status CheckSegmentFits(const std::string& name, std::size_t bytes, std::uint64_t free_bytes) {
  if (bytes <= free_bytes) return core::Ok{};
  return core::InvalidArgument(core::StrCat(
      "shared memory ", name, " needs ", MiB(bytes), " (", std::to_string(bytes), " bytes) but its filesystem (/dev/shm) has ",
      MiB(free_bytes), " free: lower sharedMemory.maxFrames or sharedMemory.history (the segment takes about "
      "maxFrames x history x 80 bytes), or give the server's container a larger /dev/shm (docker/podman run "
      "--shm-size, compose shm_size, a Kubernetes emptyDir with medium: Memory and a sizeLimit)"));
}

core::Result<std::string> SegmentName(int domain, std::string_view instance) {
  if (domain < 0 || domain > 232) return core::InvalidArgument("domain " + std::to_string(domain) + " is not 0-232");
  if (instance.empty() || instance.size() > 64) {
    return core::InvalidArgument("shared-memory instance must be 1-64 characters, got " +
                                 std::to_string(instance.size()));
  }
  for (const char c : instance) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) {
      return core::InvalidArgument(core::StrCat("shared-memory instance \"", instance,
                                                "\" may hold only letters, digits, '_' and '-'"));
    }
  }
  return core::StrCat("/framegraph.", std::to_string(domain), ".", instance);
}

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

core::Result<std::unique_ptr<ShmSegmentOwner>> ShmSegmentOwner::Create(const Options& options) {
  const std::string& name = options.name;
  gid_t gid = static_cast<gid_t>(-1);
  if (!options.group.empty()) {
    std::vector<char> buf(16384);
    group g{};
    group* found = nullptr;
    if (getgrnam_r(options.group.c_str(), &g, buf.data(), buf.size(), &found) != 0 || found == nullptr) {
      return core::InvalidArgument("shared memory " + name + ": no group named \"" + options.group + "\"");
    }
    gid = found->gr_gid;
  }
  if (IsLive(name, options.beat_wait)) {
    return core::InvalidArgument("shared memory " + name +
                                 " belongs to a live server (its heartbeat is recent): give this server another "
                                 "shared_memory.instance");
  }
  // A stale object (a server killed before it could unlink it) is replaced: readers still mapping
  // it keep their pages and see its heartbeat age.
  shm_unlink(name.c_str());
  const int fd = shm_open(name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
  if (fd < 0) return Failed("shm_open", name, errno);
  const auto fail = [&](std::string_view what) {
    const int err = errno;
    close(fd);
    shm_unlink(name.c_str());
    return Failed(what, name, err);
  };
  // The mode is set explicitly: shm_open's is filtered by the umask.
  if (fchmod(fd, 0640) != 0) return fail("fchmod 0640");
  if (gid != static_cast<gid_t>(-1) && fchown(fd, static_cast<uid_t>(-1), gid) != 0) return fail("fchown");
  if (core::Status reserved = Reserve(fd, name, options.bytes); !reserved.ok()) {
    close(fd);
    shm_unlink(name.c_str());
    return std::move(reserved).error();
  }
  struct stat st{};
  if (fstat(fd, &st) != 0) return fail("fstat");
  void* p = mmap(nullptr, options.bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (p == MAP_FAILED) return fail("mmap");
  close(fd);
  std::unique_ptr<ShmSegmentOwner> owner(new ShmSegmentOwner());
  owner->name_ = name;
  owner->data_ = p;
  owner->size_ = options.bytes;
  owner->dev_ = st.st_dev;
  owner->inode_ = st.st_ino;
  return owner;
}

ShmSegmentOwner::~ShmSegmentOwner() {
  // Unlink only our own object: a newer server may have replaced a name it found stale.
  const int fd = shm_open(name_.c_str(), O_RDONLY, 0);
  if (fd >= 0) {
    struct stat st{};
    if (fstat(fd, &st) == 0 && st.st_dev == dev_ && st.st_ino == inode_) shm_unlink(name_.c_str());
    close(fd);
  }
  munmap(data_, size_);
}

core::Result<ShmMapping> ShmMapping::Open(const std::string& name) {
  const int fd = shm_open(name.c_str(), O_RDONLY, 0);
  if (fd < 0) return Failed("shm_open (read-only)", name, errno);
  struct stat st{};
  if (fstat(fd, &st) != 0) {
    const int err = errno;
    close(fd);
    return Failed("fstat", name, err);
  }
  if (st.st_size <= 0) {
    close(fd);
    return core::InvalidArgument("shared memory " + name + " is empty (its server is still creating it)");
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  void* p = mmap(nullptr, size, PROT_READ, MAP_SHARED, fd, 0);
  const int err = errno;
  close(fd);
  if (p == MAP_FAILED) return Failed("mmap PROT_READ", name, err);
  ShmMapping m;
  m.data_ = p;
  m.size_ = size;
  return m;
}

ShmMapping::ShmMapping(ShmMapping&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}

ShmMapping& ShmMapping::operator=(ShmMapping&& other) noexcept {
  if (this != &other) {
    Reset();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

ShmMapping::~ShmMapping() { Reset(); }

void ShmMapping::Reset() {
  if (data_ != nullptr) munmap(const_cast<void*>(data_), size_);
  data_ = nullptr;
  size_ = 0;
}

}  // namespace framegraph::transport
