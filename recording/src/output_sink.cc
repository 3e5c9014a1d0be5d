#include "framegraph/recording/output_sink.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "framegraph/core/str_cat.h"

namespace framegraph::recording {
namespace {

/// POSIX file descriptor; every Write goes straight to write(2) (the writer hands over whole
/// chunks, so a user-space buffer would only add a copy).
class FileSink final : public OutputSink {
 public:
  FileSink(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  ~FileSink() override {
    if (fd_ >= 0) ::close(fd_);
  }

  core::Status Write(std::span<const std::uint8_t> bytes) override {
    const std::uint8_t* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        return Failure("write");
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    return core::Ok{};
  }

  core::Status Close() override {
    if (fd_ < 0) return core::Ok{};
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) return Failure("close");
    return core::Ok{};
  }

 private:
  core::Error Failure(const char* call) const {
    return core::InvalidArgument(core::StrCat(call, " ", path_, ": ", std::strerror(errno)));
  }
  int fd_;
  std::string path_;
};

}  // namespace

core::Result<std::unique_ptr<OutputSink>> OpenFileSink(const std::string& path, bool overwrite) {
  if (path.empty()) return core::InvalidArgument("no output file given");
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (overwrite ? O_TRUNC : O_EXCL);
  const int fd = ::open(path.c_str(), flags, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return core::InvalidArgument(core::StrCat(path, " already exists (pass --overwrite to replace it)"));
    return core::InvalidArgument(core::StrCat("cannot create ", path, ": ", std::strerror(errno)));
  }
  return std::unique_ptr<OutputSink>(std::make_unique<FileSink>(fd, path));
}

}  // namespace framegraph::recording
