#include "framegraph/server/snapshot.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace framegraph::server {
namespace {

constexpr char kMagic[8] = {'F', 'G', 'S', 'N', 'A', 'P', '1', '\n'};
constexpr std::size_t kHeaderBytes = 8 + 8 + 4;
constexpr std::uint32_t kFormatVersion = 1;

std::uint32_t Crc32(const std::string& bytes) {
  return static_cast<std::uint32_t>(
      ::crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

void PutLe(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
std::uint64_t GetLe(const std::string& in, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(in[at + static_cast<std::size_t>(i)]);
  return v;
}

std::string Errno(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

void WriteAll(int fd, const std::string& bytes, const std::string& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(Errno("snapshot: cannot write", path));
    }
    done += static_cast<std::size_t>(n);
  }
}

std::string DirectoryOf(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

}  // namespace

std::optional<snapshot::Snapshot> LoadSnapshot(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (errno == ENOENT) return std::nullopt;
    throw std::runtime_error(Errno("snapshot: cannot read", path));
  }
  std::ostringstream buf;
  buf << in.rdbuf();
  const std::string bytes = buf.str();
  const auto fail = [&path](const std::string& what) {
    return std::runtime_error("snapshot '" + path + "': " + what +
                              " (start with --discard-snapshot to start empty, or restore the file)");
  };
  const std::size_t magic_bytes = std::min(bytes.size(), sizeof kMagic);
  if (std::memcmp(bytes.data(), kMagic, magic_bytes) != 0) throw fail("not a framegraph snapshot (wrong magic)");
  if (bytes.size() < kHeaderBytes) {
    throw fail("truncated at byte " + std::to_string(bytes.size()) + " of its " + std::to_string(kHeaderBytes) +
               "-byte header");
  }
  const std::uint64_t length = GetLe(bytes, 8, 8);
  const auto crc = static_cast<std::uint32_t>(GetLe(bytes, 16, 4));
  if (bytes.size() - kHeaderBytes != length) {
    throw fail("truncated: the file is " + std::to_string(bytes.size()) + " bytes, its header says " +
               std::to_string(length + kHeaderBytes));
  }
  const std::string payload = bytes.substr(kHeaderBytes);
  if (Crc32(payload) != crc) throw fail("corrupt: CRC-32 mismatch");
  snapshot::Snapshot s;
  if (!s.ParseFromString(payload)) throw fail("corrupt: not a Snapshot message");
  if (s.format_version() != kFormatVersion) {
    throw fail("format version " + std::to_string(s.format_version()) + ", this framegraphd reads " +
               std::to_string(kFormatVersion));
  }
  return s;
}

void SaveSnapshot(const std::string& path, const snapshot::Snapshot& snapshot) {
  std::string payload;
  if (!snapshot.SerializeToString(&payload)) throw std::runtime_error("snapshot: cannot serialise");
  std::string bytes(kMagic, sizeof kMagic);
  PutLe(bytes, payload.size(), 8);
  PutLe(bytes, Crc32(payload), 4);
  bytes += payload;
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0640);
  if (fd < 0) throw std::runtime_error(Errno("snapshot: cannot create", tmp));
  try {
    WriteAll(fd, bytes, tmp);
    if (::fsync(fd) != 0) throw std::runtime_error(Errno("snapshot: cannot fsync", tmp));
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(Errno("snapshot: cannot rename to", path));
  // The rename itself is durable only once the directory is.
  const std::string dir = DirectoryOf(path);
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

// ---------------------------------------------------------------------------------------------
DurableState::DurableState(std::string path, std::string server_id, std::shared_ptr<spdlog::logger> log)
    : path_(std::move(path)), server_id_(std::move(server_id)), log_(std::move(log)) {}

void DurableState::RecordSet(const core::SetRequest& set) {
  std::lock_guard lock(mutex_);
  transforms_[set.child] = set;
  ++recorded_;
}

void DurableState::RecordStreamCreated(const core::CreateStreamOp& op) {
  std::lock_guard lock(mutex_);
  streams_[op.name] = op;
  ++recorded_;
}

void DurableState::RecordStreamDeleted(const std::string& name) {
  std::lock_guard lock(mutex_);
  if (streams_.erase(name) != 0) ++recorded_;
}

snapshot::Snapshot DurableState::ToSnapshot() const {
  snapshot::Snapshot s;
  s.set_format_version(kFormatVersion);
  s.set_server_id(server_id_);
  s.set_written_unix_ns(core::ToNanoseconds(
      std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now())));
  std::lock_guard lock(mutex_);
  for (const auto& [child, t] : transforms_) {
    snapshot::ServiceTransform* out = s.add_transforms();
    out->set_parent(t.parent);
    out->set_child(t.child);
    out->set_stamp_ns(core::ToNanoseconds(t.stamp));
    out->set_is_static(t.is_static);
    out->mutable_translation()->set_x(t.p_PoCo_P.x());
    out->mutable_translation()->set_y(t.p_PoCo_P.y());
    out->mutable_translation()->set_z(t.p_PoCo_P.z());
    out->mutable_rotation()->set_w(t.q_PC.w);
    out->mutable_rotation()->set_x(t.q_PC.x);
    out->mutable_rotation()->set_y(t.q_PC.y);
    out->mutable_rotation()->set_z(t.q_PC.z);
    out->set_authority(t.authority);
  }
  for (const auto& [name, op] : streams_) {
    config::PoseStream* out = s.add_pose_streams();
    out->set_name(op.name);
    out->set_target(op.target);
    out->set_source(op.source);
    out->set_rate_hz(op.rate_hz);
  }
  return s;
}

core::Status DurableState::Flush() {
  if (path_.empty()) return core::Ok{};
  std::unique_lock lock(mutex_);
  const std::uint64_t wanted = recorded_;
  for (;;) {
    if (durable_ >= wanted) return core::Ok{};
    if (!writing_) break;
    written_.wait(lock);  // a write in progress may not include ours: wait and look again
  }
  // This caller writes for everybody who recorded so far.
  writing_ = true;
  const std::uint64_t version = recorded_;
  lock.unlock();
  core::Status status = core::Ok{};
  try {
    SaveSnapshot(path_, ToSnapshot());
  } catch (const std::exception& e) {
    log_->error("{}", e.what());
    status = core::InvalidArgument(std::string("not stored durably: ") + e.what());
  }
  lock.lock();
  writing_ = false;
  if (status) durable_ = std::max(durable_, version);
  written_.notify_all();
  return status;
}

std::vector<core::SetRequest> TransformsOf(const snapshot::Snapshot& s) {
  std::vector<core::SetRequest> out;
  for (const auto& t : s.transforms()) {
    core::SetRequest r;
    r.parent = t.parent();
    r.child = t.child();
    r.stamp = core::FromNanoseconds(t.stamp_ns());
    r.is_static = t.is_static();
    r.p_PoCo_P = {t.translation().x(), t.translation().y(), t.translation().z()};
    r.q_PC = {t.rotation().w(), t.rotation().x(), t.rotation().y(), t.rotation().z()};
    r.authority = t.authority();
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<core::CreateStreamOp> StreamsOf(const snapshot::Snapshot& s) {
  std::vector<core::CreateStreamOp> out;
  for (const auto& p : s.pose_streams()) out.push_back(core::CreateStreamOp{p.name(), p.target(), p.source(), p.rate_hz()});
  return out;
}

}  // namespace framegraph::server
