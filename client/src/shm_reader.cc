#include "shm_reader.h"

#include <thread>
#include <utility>

#include "framegraph/core/str_cat.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::client::internal {

ShmReader::ShmReader(int domain, const std::string& instance, std::chrono::milliseconds stale_after)
    : stale_after_ns_(std::chrono::nanoseconds(stale_after).count()) {
  core::Result<std::string> name = transport::SegmentName(domain, instance);
  if (name) {
    name_ = *name;
  } else {
    name_error_ = name.error().message;
  }
}

bool ShmReader::Usable(const Mapped& m) const {
  return m.view.state() == core::SegmentState::kLive && m.view.complete() &&
         transport::MonotonicNs() - m.view.heartbeat_ns() < stale_after_ns_;
}

void ShmReader::SetWhyNot(std::string why) {
  std::lock_guard<std::mutex> lock(why_mu_);
  why_not_ = std::move(why);
}

std::string ShmReader::why_not() const {
  std::lock_guard<std::mutex> lock(why_mu_);
  return why_not_;
}

std::shared_ptr<const ShmReader::Mapped> ShmReader::Current() {
  std::shared_ptr<const Mapped> m = current_.load(std::memory_order_acquire);
  if (m && Usable(*m)) return m;
  if (m) SetWhyNot(core::StrCat("shared memory ", name_, ": its server is not live (stale heartbeat, or closed)"));
  if (!name_error_.empty()) {
    SetWhyNot(name_error_);
    return nullptr;
  }
  // Stale, closed, incomplete or none: look for the server's current segment, not too often (a
  // host without one would otherwise pay a shm_open per call).
  std::unique_lock<std::mutex> lock(remap_mu_, std::try_to_lock);
  const auto now = std::chrono::steady_clock::now();
  if (!lock.owns_lock() || now < next_remap_) return nullptr;  // why_not_ still says why
  next_remap_ = now + kRemapInterval;
  core::Result<transport::ShmMapping> mapping = transport::ShmMapping::Open(name_);
  if (!mapping) {
    current_.store(nullptr, std::memory_order_release);  // unmap the dead one once its readers finish
    SetWhyNot(mapping.error().message);
    return nullptr;
  }
  core::Result<core::SegmentView> view = core::SegmentView::Open(mapping->data(), mapping->size());
  if (!view) {
    current_.store(nullptr, std::memory_order_release);
    SetWhyNot(core::StrCat("shared memory ", name_, ": ", view.error().message));
    return nullptr;
  }
  auto fresh = std::make_shared<const Mapped>(Mapped{std::move(*mapping), *view});
  if (!Usable(*fresh)) {
    current_.store(nullptr, std::memory_order_release);
    SetWhyNot(core::StrCat("shared memory ", name_,
                           ": its server is not live (heartbeat too old, closed, or the segment is full)"));
    return nullptr;
  }
  current_.store(fresh, std::memory_order_release);
  mappings_.fetch_add(1, std::memory_order_relaxed);
  return fresh;
}

namespace {

/// One op's reply from the segment, or nullopt if the segment cannot answer it exactly. A plain
/// lookup (no time travel) takes the segment's direct path, with Execute's checks around it, so
/// its reply is Execute's without the request dispatch; everything else goes through Execute.
std::optional<core::Reply> Answer(const core::SegmentView& view, const core::Request& request) {
  const auto* lookup = std::get_if<core::LookupRequest>(&request);
  if (lookup == nullptr || lookup->query.time_travel) return view.Execute(request);
  const core::TransformQuery& q = lookup->query;
  if (core::Status s = core::CheckLookupQuery(q); !s) return core::Reply(std::move(s).error());
  std::optional<core::Result<core::StampedTransform>> X_TS =
      view.Lookup(q.target, q.source, core::QueryTime::FromEdge(q.time));
  if (!X_TS) return std::nullopt;
  return core::LookupReplyFrom(std::move(*X_TS));
}

}  // namespace

std::optional<std::vector<core::ServiceResult>> ShmReader::Call(const std::vector<core::ServiceOp>& ops) {
  for (const core::ServiceOp& op : ops) {
    const auto* request = std::get_if<core::Request>(&op);
    if (request == nullptr || !core::IsReadOnly(*request)) {
      SetWhyNot("the call holds an op that only the service answers");
      return std::nullopt;
    }
  }
  // What the wire refuses, the service path refuses with its own texts: leave those to it.
  if (!transport::CheckWireLimits(ops).ok()) {
    SetWhyNot("the call holds a value the DDS wire refuses");
    return std::nullopt;
  }
  const std::shared_ptr<const Mapped> m = Current();
  if (!m) return std::nullopt;
  std::vector<core::ServiceResult> results;
  results.reserve(ops.size());
  for (const core::ServiceOp& op : ops) {
    std::optional<core::Reply> reply = Answer(m->view, std::get<core::Request>(op));
    // A ring stays torn when its writer was preempted mid-write: give it the CPU, a few times.
    for (int retry = 0; !reply && retry < kTornCallRetries; ++retry) {
      std::this_thread::yield();
      reply = Answer(m->view, std::get<core::Request>(op));
    }
    if (!reply) {
      SetWhyNot(core::StrCat("shared memory ", name_,
                             ": a read it cannot answer exactly (torn, truncated history, or the segment changed)"));
      return std::nullopt;
    }
    results.emplace_back(std::move(*reply));
  }
  answered_.fetch_add(1, std::memory_order_relaxed);
  return results;
}

}  // namespace framegraph::client::internal
