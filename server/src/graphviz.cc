#include "framegraph/server/graphviz.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>

extern char** environ;

namespace framegraph::server {
namespace {

using Clock = std::chrono::steady_clock;

/// A file descriptor closed on scope exit.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() { Close(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_;
};

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

RenderError Error(RenderError::Kind kind, std::string message) { return RenderError{kind, std::move(message)}; }

/// The posix_spawn attributes and file actions, destroyed on scope exit.
struct Spawn {
  posix_spawnattr_t attr;
  posix_spawn_file_actions_t actions;
  Spawn() {
    posix_spawnattr_init(&attr);
    posix_spawn_file_actions_init(&actions);
  }
  ~Spawn() {
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
  }
  Spawn(const Spawn&) = delete;
  Spawn& operator=(const Spawn&) = delete;
};

/// Kills the child's process group and reaps the child.
void KillAndReap(pid_t pid) {
  ::kill(-pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
}

}  // namespace

std::string DotQuote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

SvgOrError RunDot(const std::string& dot_text, const DotOptions& options) {
  // The input as an in-memory file: the child reads it at its own pace, nobody writes to a pipe.
  Fd input(::memfd_create("framegraph-dot-input", MFD_CLOEXEC));
  if (input.get() < 0) return Error(RenderError::Kind::kFailed, Errno("memfd_create"));
  for (std::size_t done = 0; done < dot_text.size();) {
    const ssize_t n = ::write(input.get(), dot_text.data() + done, dot_text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Error(RenderError::Kind::kFailed, Errno("write(memfd)"));
    done += static_cast<std::size_t>(n);
  }
  if (::lseek(input.get(), 0, SEEK_SET) != 0) return Error(RenderError::Kind::kFailed, Errno("lseek(memfd)"));
  int out_pipe[2];
  int err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) return Error(RenderError::Kind::kFailed, Errno("pipe2"));
  Fd out_read(out_pipe[0]);
  Fd out_write(out_pipe[1]);
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) return Error(RenderError::Kind::kFailed, Errno("pipe2"));
  Fd err_read(err_pipe[0]);
  Fd err_write(err_pipe[1]);

  Spawn spawn;
  posix_spawn_file_actions_adddup2(&spawn.actions, input.get(), STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&spawn.actions, out_write.get(), STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&spawn.actions, err_write.get(), STDERR_FILENO);
  // Nothing of the server's (DDS sockets, the HTTP listener) leaks into the child.
  posix_spawn_file_actions_addclosefrom_np(&spawn.actions, STDERR_FILENO + 1);
  // Its own process group (so a timeout kills whatever it started, too), no blocked signals
  // (framegraphd blocks SIGINT/SIGTERM in every thread for its sigwait), default dispositions.
  sigset_t none;
  sigemptyset(&none);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setflags(&spawn.attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&spawn.attr, 0);
  posix_spawnattr_setsigmask(&spawn.attr, &none);
  posix_spawnattr_setsigdefault(&spawn.attr, &defaults);

  std::string command = options.command;
  std::string format = "-Tsvg";
  char* argv[] = {command.data(), format.data(), nullptr};
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, command.c_str(), &spawn.actions, &spawn.attr, argv, environ);
  if (rc != 0) {
    return Error(rc == ENOENT || rc == EACCES ? RenderError::Kind::kUnavailable : RenderError::Kind::kFailed,
                 "cannot run Graphviz's '" + options.command + "': " + std::strerror(rc) +
                     (rc == ENOENT ? " (install the graphviz package)" : ""));
  }
  input.Close();
  out_write.Close();
  err_write.Close();

  const auto deadline = Clock::now() + options.timeout;
  std::string svg;
  std::string errors;
  constexpr std::size_t kMaxErrorBytes = 2048;
  bool out_open = true;
  bool err_open = true;
  char buf[16384];
  while (out_open || err_open) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) {
      KillAndReap(pid);
      return Error(RenderError::Kind::kTimeout,
                   "Graphviz's dot took longer than " + std::to_string(options.timeout.count()) + " ms (killed)");
    }
    pollfd fds[2] = {{out_open ? out_read.get() : -1, POLLIN, 0}, {err_open ? err_read.get() : -1, POLLIN, 0}};
    const int ready = ::poll(fds, 2, static_cast<int>(left));
    if (ready < 0 && errno != EINTR) {
      const std::string why = Errno("poll");
      KillAndReap(pid);
      return Error(RenderError::Kind::kFailed, why);
    }
    if (ready <= 0) continue;
    if (out_open && (fds[0].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      const ssize_t n = ::read(out_read.get(), buf, sizeof buf);
      if (n > 0) {
        svg.append(buf, static_cast<std::size_t>(n));
        if (svg.size() > options.max_output_bytes) {
          KillAndReap(pid);
          return Error(RenderError::Kind::kTooLarge, "Graphviz's SVG passed " +
                                                          std::to_string(options.max_output_bytes) + " bytes (killed)");
        }
      } else if (n == 0 || errno != EINTR) {
        out_open = false;
      }
    }
    if (err_open && (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      const ssize_t n = ::read(err_read.get(), buf, sizeof buf);
      if (n > 0) {
        errors.append(buf, std::min(static_cast<std::size_t>(n), kMaxErrorBytes - std::min(kMaxErrorBytes, errors.size())));
      } else if (n == 0 || errno != EINTR) {
        err_open = false;
      }
    }
  }
  // Both outputs closed: the child is exiting (or closed them and lingers: still bounded).
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) return Error(RenderError::Kind::kFailed, Errno("waitpid"));
    if (Clock::now() >= deadline) {
      KillAndReap(pid);
      return Error(RenderError::Kind::kTimeout, "Graphviz's dot did not exit within " +
                                                    std::to_string(options.timeout.count()) + " ms (killed)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  while (!errors.empty() && (errors.back() == '\n' || errors.back() == '\r')) errors.pop_back();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string how = WIFEXITED(status) ? "exited " + std::to_string(WEXITSTATUS(status))
                                              : "was killed by signal " + std::to_string(WTERMSIG(status));
    return Error(RenderError::Kind::kFailed,
                 "Graphviz's dot " + how + (errors.empty() ? std::string() : ": " + errors));
  }
  const std::size_t start = svg.find("<svg");
  if (start == std::string::npos) return Error(RenderError::Kind::kFailed, "Graphviz's dot printed no <svg> element");
  svg.erase(0, start);
  return svg;
}

SvgRenderer::SvgRenderer(DotOptions options, std::chrono::milliseconds retry_after)
    : options_(std::move(options)), retry_after_(retry_after) {}

SvgOrError SvgRenderer::Render(const std::string& dot_text) {
  std::lock_guard lock(mutex_);
  const bool failed = std::holds_alternative<RenderError>(last_);
  if (have_last_ && dot_text == last_text_ && (!failed || Clock::now() - last_at_ < retry_after_)) return last_;
  ++runs_;
  last_ = RunDot(dot_text, options_);
  last_text_ = dot_text;
  last_at_ = Clock::now();
  have_last_ = true;
  return last_;
}

std::size_t SvgRenderer::runs() const {
  std::lock_guard lock(mutex_);
  return runs_;
}

}  // namespace framegraph::server
