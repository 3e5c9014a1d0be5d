#include "framegraph/transport/topics.h"

#include <cstdio>

namespace framegraph::transport {

Qos TfWriterQos() { return std::move(Qos().Reliable().Volatile().KeepLast(100)); }
Qos TfReaderQos() { return std::move(Qos().Reliable().Volatile().KeepAll()); }
Qos TfStaticWriterQos() { return std::move(Qos().Reliable().TransientLocal(1).KeepLast(1)); }
Qos TfStaticReaderQos() { return std::move(Qos().Reliable().TransientLocal(1).KeepAll()); }
Qos RosTfWriterQos() { return std::move(Qos().Reliable().Volatile().KeepLast(100).Xcdr1().NoAutodispose()); }
Qos RosTfReaderQos() { return std::move(Qos().Reliable().Volatile().KeepLast(100).Xcdr1()); }
Qos RosTfStaticWriterQos() {
  return std::move(Qos().Reliable().TransientLocal(1).KeepLast(1).Xcdr1().NoAutodispose());
}
Qos RosTfStaticReaderQos() { return std::move(Qos().Reliable().TransientLocal(100).KeepLast(100).Xcdr1()); }
// max_blocking_time 0: a throttled write (unacknowledged data above Cyclone's WHC high-water
// mark) fails at once instead of blocking, so a client never blocks Cyclone's receive thread,
// which is where the acknowledgements that end the throttling arrive (ClientChannel::TrySend).
// KEEP_LAST, not KEEP_ALL: Cyclone throttles a writer while its unacknowledged bytes exceed the
// WHC high-water mark (30 kB at first), and a server killed with -9 stays matched, acknowledging
// nothing, until its lease expires (10 s). With KEEP_ALL that locked a client out of the *new*
// server for up to that long (issue 11, defect 4); a KEEP_LAST writer's history holds at most
// kRequestHistory samples, so single requests (~100 bytes) can never reach the mark. The cost: a
// request that drops out of the history unacknowledged cannot be retransmitted, so the client's
// call engine keeps fewer than kRequestHistory calls in flight per replica (its window,
// client/src/call_engine.h): a request still unanswered is always in the history.
Qos RequestWriterQos() { return std::move(Qos().Reliable(0).Volatile().KeepLast(kRequestHistory)); }
Qos RequestReaderQos() { return std::move(Qos().Reliable().Volatile().KeepAll()); }
// Per-client instances; KEEP_LAST deep enough for any client's outstanding async calls, so a
// slow client can never block the writer (and with it the server's listener).
Qos ReplyWriterQos() { return std::move(Qos().Reliable().Volatile().KeepLast(kReplyHistory)); }
Qos ReplyReaderQos() { return std::move(Qos().Reliable().Volatile().KeepAll()); }
int32_t PoseWriterStrength(const std::string& server_id) {
  // FNV-1a, not std::hash: the same number in every build and every language.
  std::uint32_t h = 2166136261u;
  for (const char c : server_id) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 16777619u;
  }
  return static_cast<int32_t>(h & 0x7fffffffu);
}
Qos PoseWriterQos(int32_t strength) {
  return std::move(
      Qos().Reliable().TransientLocal(1).KeepLast(1).Exclusive(strength).ManualLiveliness(kPoseLivelinessLease));
}
Qos PoseReaderQos() {
  return std::move(Qos().Reliable().TransientLocal(1).KeepLast(16).Exclusive());
}
Qos PoseStreamsWriterQos() { return std::move(Qos().Reliable().TransientLocal(1).KeepLast(1)); }
Qos PoseStreamsReaderQos() { return std::move(Qos().Reliable().TransientLocal(1).KeepAll()); }
Qos StatsWriterQos() { return std::move(Qos().Reliable().Volatile().KeepLast(1)); }
Qos StatsReaderQos() { return std::move(Qos().Reliable().Volatile().KeepLast(1)); }

std::uint32_t ReplyBucket(const Guid128& client) {
  std::uint32_t h = 2166136261u;
  const auto mix = [&h](std::uint8_t byte) {
    h ^= byte;
    h *= 16777619u;
  };
  for (int i = 7; i >= 0; --i) mix(static_cast<std::uint8_t>(client.hi >> (8 * i)));
  for (int i = 7; i >= 4; --i) mix(static_cast<std::uint8_t>(client.lo >> (8 * i)));
  return h % kReplyBuckets;
}

std::string ReplyPartition(const Guid128& client) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "framegraph.reply.%02x", static_cast<unsigned>(ReplyBucket(client)));
  return buf;
}

std::string ServerPartition(const Guid128& server) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s%016llx%08llx", kServerPartitionPrefix, static_cast<unsigned long long>(server.hi),
                static_cast<unsigned long long>(server.lo >> 32));
  return buf;
}

std::vector<std::string> PartitionsOf(const dds_qos_t* qos) {
  std::vector<std::string> out;
  if (qos == nullptr) return out;
  uint32_t n = 0;
  char** names = nullptr;
  if (!dds_qget_partition(qos, &n, &names)) return out;
  for (uint32_t i = 0; i < n; ++i) {
    if (names[i] != nullptr) out.emplace_back(names[i]);
    dds_free(names[i]);
  }
  dds_free(names);
  return out;
}

Entity CreateTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor, const char* name) {
  return Entity(dds_create_topic(participant, descriptor, name, nullptr, nullptr), "dds_create_topic");
}

}  // namespace framegraph::transport
