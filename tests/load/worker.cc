#include "worker.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

extern char** environ;

namespace framegraph::load {
namespace {

constexpr char kMagic[4] = {'F', 'G', 'L', 'R'};
// Plausibility bounds of a decoded frame: far above any real run (a 1-hour run at 100k req/s is
// 3.6e8 samples), far below what would exhaust memory by accident.
constexpr std::uint64_t kMaxLatencySamples = std::uint64_t{1} << 32;
constexpr std::uint64_t kMaxFailureLength = 1 << 16;
constexpr std::uint64_t kMaxFrameBytes = kMaxLatencySamples * sizeof(std::uint32_t) + (1 << 24);

// Fixed-width integers in host byte order: both ends of the pipe are this binary on this machine.
template <typename T>
void Put(std::string* out, T v) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  out->append(buf, sizeof(T));
}

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  bool Get(T* v) {
    if (bytes_.size() < sizeof(T)) return false;
    std::memcpy(v, bytes_.data(), sizeof(T));
    bytes_.remove_prefix(sizeof(T));
    return true;
  }
  bool GetBytes(std::size_t n, std::string_view* v) {
    if (bytes_.size() < n) return false;
    *v = bytes_.substr(0, n);
    bytes_.remove_prefix(n);
    return true;
  }
  bool empty() const { return bytes_.empty(); }
  std::size_t size() const { return bytes_.size(); }

 private:
  std::string_view bytes_;
};

/// A pipe whose ends are close-on-exec (so no other child inherits them) and above stdio.
void MakePipe(int fds[2]) {
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe2: ") + std::strerror(errno));
  for (int i = 0; i < 2; ++i) {
    if (fds[i] > 2) continue;
    const int moved = fcntl(fds[i], F_DUPFD_CLOEXEC, 3);
    close(fds[i]);
    fds[i] = moved;
  }
}

void CloseFd(int* fd) {
  if (*fd >= 0) close(*fd);
  *fd = -1;
}

}  // namespace

// ---- encoding ---------------------------------------------------------------------------------
std::string EncodeResult(const ClientResult& r) {
  std::string body;
  body.append(kMagic, sizeof kMagic);
  const Counts& c = r.counts;
  for (std::uint64_t v : {c.requests, c.ops, c.ok, c.wrong, c.errors, c.timeouts, c.foreign, c.late, c.throttled,
                          c.connect_failures, c.behind}) {
    Put(&body, v);
  }
  Put(&body, c.first_send_ns);
  Put(&body, c.last_reply_ns);
  Put(&body, static_cast<std::uint64_t>(r.latency_ns.size()));
  body.append(reinterpret_cast<const char*>(r.latency_ns.data()), r.latency_ns.size() * sizeof(std::uint32_t));
  Put(&body, static_cast<std::uint64_t>(r.samples_of_failures.size()));
  for (const auto& w : r.samples_of_failures) {
    const std::string_view text = std::string_view(w).substr(0, kMaxFailureLength);
    Put(&body, static_cast<std::uint64_t>(text.size()));
    body.append(text);
  }
  std::string frame;
  Put(&frame, static_cast<std::uint64_t>(body.size()));
  return frame + body;
}

bool DecodeResult(std::string_view bytes, ClientResult* out) {
  Reader in(bytes);
  std::uint64_t length = 0;
  if (!in.Get(&length) || length != in.size()) return false;
  std::string_view magic;
  if (!in.GetBytes(sizeof kMagic, &magic) || magic != std::string_view(kMagic, sizeof kMagic)) return false;
  ClientResult r;
  Counts& c = r.counts;
  for (std::uint64_t* v : {&c.requests, &c.ops, &c.ok, &c.wrong, &c.errors, &c.timeouts, &c.foreign, &c.late,
                           &c.throttled, &c.connect_failures, &c.behind}) {
    if (!in.Get(v)) return false;
  }
  if (!in.Get(&c.first_send_ns) || !in.Get(&c.last_reply_ns)) return false;
  std::uint64_t n = 0;
  if (!in.Get(&n) || n > kMaxLatencySamples || n * sizeof(std::uint32_t) > in.size()) return false;
  std::string_view samples;
  if (!in.GetBytes(n * sizeof(std::uint32_t), &samples)) return false;
  r.latency_ns.resize(n);
  std::memcpy(r.latency_ns.data(), samples.data(), samples.size());
  std::uint64_t failures = 0;
  if (!in.Get(&failures) || failures > in.size() / sizeof(std::uint64_t)) return false;
  for (std::uint64_t i = 0; i < failures; ++i) {
    std::uint64_t len = 0;
    std::string_view text;
    if (!in.Get(&len) || len > kMaxFailureLength || !in.GetBytes(len, &text)) return false;
    r.samples_of_failures.emplace_back(text);
  }
  if (!in.empty()) return false;
  *out = std::move(r);
  return true;
}

std::string EncodePhase(const Phase& p) {
  return std::to_string(p.start_ns) + " " + std::to_string(p.end_ns) + " " + std::to_string(p.max_requests) + "\n";
}

std::optional<Phase> DecodePhase(std::string_view line) {
  const std::string text(line);
  long long start = 0, end = 0, max = 0;
  char nl = 0;
  int used = 0;
  if (std::sscanf(text.c_str(), "%lld %lld %lld%c%n", &start, &end, &max, &nl, &used) != 4 || nl != '\n' ||
      static_cast<std::size_t>(used) != text.size() || end < start || max < 0) {
    return std::nullopt;
  }
  return Phase{start, end, max};
}

// ---- fd helpers -------------------------------------------------------------------------------
bool WriteAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

bool ReadExactly(int fd, std::size_t n, std::string* out) {
  out->resize(n);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t k = read(fd, out->data() + got, n - got);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    got += static_cast<std::size_t>(k);
  }
  return true;
}

namespace {
/// One length-prefixed frame from `fd` (the prefix included, as DecodeResult wants it).
bool ReadFrame(int fd, std::string* frame) {
  std::string prefix;
  if (!ReadExactly(fd, sizeof(std::uint64_t), &prefix)) return false;
  std::uint64_t length = 0;
  std::memcpy(&length, prefix.data(), sizeof length);
  if (length > kMaxFrameBytes) return false;
  std::string body;
  if (!ReadExactly(fd, static_cast<std::size_t>(length), &body)) return false;
  *frame = prefix + body;
  return true;
}
}  // namespace

// ---- parent side ------------------------------------------------------------------------------
WorkerProcess::WorkerProcess(const std::vector<std::string>& args) {
  if (args.empty()) throw std::invalid_argument("WorkerProcess: no command");
  int to[2], from[2];
  MakePipe(to);
  try {
    MakePipe(from);
  } catch (...) {
    close(to[0]);
    close(to[1]);
    throw;
  }
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, to[0], 0);    // dup2 clears close-on-exec on 0 and 1
  posix_spawn_file_actions_adddup2(&fa, from[1], 1);
  const int rc = posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(to[0]);
  close(from[1]);
  to_worker_ = to[1];
  from_worker_ = from[0];
  if (rc != 0) {
    pid_ = -1;
    CloseFd(&to_worker_);
    CloseFd(&from_worker_);
    throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  }
}

WorkerProcess::~WorkerProcess() {
  CloseFd(&to_worker_);
  CloseFd(&from_worker_);
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
}

WorkerProcess::WorkerProcess(WorkerProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      to_worker_(std::exchange(other.to_worker_, -1)),
      from_worker_(std::exchange(other.from_worker_, -1)),
      ready_(other.ready_) {}

bool WorkerProcess::WaitReady() {
  if (ready_) return true;
  std::string r;
  ready_ = ReadExactly(from_worker_, 1, &r) && r == "R";
  return ready_;
}

bool WorkerProcess::Go(const Phase& phase) { return to_worker_ >= 0 && WriteAll(to_worker_, EncodePhase(phase)); }

bool WorkerProcess::Collect(ClientResult* out) {
  std::string frame;
  return ReadFrame(from_worker_, &frame) && DecodeResult(frame, out);
}

bool WorkerProcess::Finish() {
  CloseFd(&to_worker_);
  CloseFd(&from_worker_);
  if (pid_ <= 0) return false;
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// ---- worker side ------------------------------------------------------------------------------
WorkerChannel::WorkerChannel() : in_(dup(0)), out_(dup(1)) {
  // Anything else that writes to stdout from now on lands on stderr, not in a result frame.
  dup2(2, 1);
  if (in_ < 0 || out_ < 0) throw std::runtime_error("worker: cannot take over stdin/stdout");
  fcntl(in_, F_SETFD, FD_CLOEXEC);
  fcntl(out_, F_SETFD, FD_CLOEXEC);
}

WorkerChannel::~WorkerChannel() {
  CloseFd(&in_);
  CloseFd(&out_);
}

bool WorkerChannel::SignalReady() { return WriteAll(out_, "R"); }

std::optional<Phase> WorkerChannel::NextPhase() {
  std::string line;
  for (;;) {
    char ch = 0;
    const ssize_t n = read(in_, &ch, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return std::nullopt;  // EOF: the parent is done with this worker
    line += ch;
    if (ch == '\n') return DecodePhase(line);
    if (line.size() > 128) return std::nullopt;
  }
}

bool WorkerChannel::SendResult(const ClientResult& r) { return WriteAll(out_, EncodeResult(r)); }

}  // namespace framegraph::load
