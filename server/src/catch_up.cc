#include "framegraph/server/catch_up.h"

#include <algorithm>

#include "framegraph.h"
#include "framegraph/transport/domain.h"
#include "framegraph/core/service.h"
#include "framegraph/transport/wire_mapping.h"
#include "framegraph/transport/topics.h"

namespace framegraph::server {

const char* ToString(CatchUpVerdict v) {
  switch (v) {
    case CatchUpVerdict::kWait:
      return "catching up";
    case CatchUpVerdict::kAlone:
      return "no serving replica found";
    case CatchUpVerdict::kCaughtUp:
      return "caught up with the serving replicas";
    case CatchUpVerdict::kGaveUp:
      return "catch-up window over";
  }
  return "?";
}

CatchUpVerdict DecideCatchUp(std::chrono::steady_clock::duration elapsed, const std::vector<PeerState>& peers,
                             const CatchUpOptions& options) {
  if (elapsed >= options.max_wait) return CatchUpVerdict::kGaveUp;
  bool serving = false;
  for (const PeerState& p : peers) {
    if (!p.reached) return CatchUpVerdict::kWait;
    if (p.serving) {
      serving = true;
      if (!p.frames || p.missing > 0) return CatchUpVerdict::kWait;
    }
  }
  if (serving) return CatchUpVerdict::kCaughtUp;
  return elapsed >= options.discovery ? CatchUpVerdict::kAlone : CatchUpVerdict::kWait;
}

namespace {
/// Replicas are named by their participant GUID with the entity id cleared, as ClientChannel names
/// them (24 hex digits of prefix, then zeros), whichever of their endpoints was seen.
std::string ReplicaName(const transport::Guid128& any_guid_of_it) {
  return transport::ToString(transport::ParticipantOf(any_guid_of_it));
}
}  // namespace

PeerWatch::PeerWatch(dds_entity_t participant) : own_(ReplicaName(transport::EntityGuid(participant))) {
  topic_ = transport::CreateTopic(participant, &framegraph_wire_Stats_desc, transport::kStatsTopic);
  stats_reader_ = transport::Entity(
      dds_create_reader(participant, topic_.get(), transport::StatsReaderQos().get(), nullptr),
      "dds_create_reader(stats, catch-up)");
  channel_ = std::make_unique<transport::ClientChannel>(
      participant, [this](const framegraph_wire_Reply& reply) { OnReply(reply); });
}

PeerWatch::~PeerWatch() { channel_.reset(); }  // first: its listener writes the maps

void PeerWatch::OnReply(const framegraph_wire_Reply& reply) {
  // Cyclone's thread: decode and record, nothing else.
  if (reply.results._length != 1) return;
  const core::ServiceResult result = transport::FromWire(reply.results._buffer[0]);
  const auto* r = std::get_if<core::Reply>(&result);
  const auto* frames = r == nullptr ? nullptr : std::get_if<core::FramesReply>(r);
  if (frames == nullptr) return;  // an error (busy, say): asked again after kAskAgain
  std::vector<std::string> names;
  names.reserve(frames->frames.size());
  for (const core::FrameInfo& f : frames->frames) names.push_back(f.name);
  std::lock_guard lock(mutex_);
  const auto it = asked_.find(reply.seq);
  if (it == asked_.end()) return;
  listed_[it->second] = std::move(names);
}

std::vector<PeerState> PeerWatch::Peers() {
  const auto now = std::chrono::steady_clock::now();
  std::vector<PeerState> peers;
  for (const transport::Guid128& server : channel_->SyncServers()) {
    PeerState p;
    p.server_id = ReplicaName(server);
    if (p.server_id == own_) continue;
    p.serving = true;
    bool ask = false;
    {
      std::lock_guard lock(mutex_);
      if (const auto it = listed_.find(p.server_id); it != listed_.end()) {
        p.frames = it->second;
      } else if (const auto at = last_asked_.find(p.server_id); at == last_asked_.end() || now - at->second >= kAskAgain) {
        ask = channel_->Connected(server);
      }
    }
    if (ask) {
      const std::vector<core::ServiceOp> ops{core::ServiceOp(core::Request(core::FramesRequest{}))};
      std::uint64_t seq;
      {
        std::lock_guard lock(mutex_);
        seq = next_seq_++;
        asked_[seq] = p.server_id;
        last_asked_[p.server_id] = now;
      }
      transport::WireRequest wire(channel_->id(), seq, ops);
      // Throttled or gone: asked again after kAskAgain.
      if (channel_->TrySend(server, wire.get()) != transport::ClientChannel::SendOutcome::kSent) {
        std::lock_guard lock(mutex_);
        last_asked_[p.server_id] = now;
      }
    }
    peers.push_back(std::move(p));
  }
  for (const transport::Guid128& g : transport::MatchedParticipants(stats_reader_.get(), /*is_writer=*/false)) {
    const std::string id = ReplicaName(g);
    if (id == own_ || std::any_of(peers.begin(), peers.end(), [&](const PeerState& p) { return p.server_id == id; })) {
      continue;
    }
    PeerState p;
    p.server_id = id;
    peers.push_back(std::move(p));
  }
  return peers;
}

}  // namespace framegraph::server
