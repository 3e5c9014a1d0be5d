#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"

namespace framegraph::transport {

/// Topic names (idl/framegraph.idl states the QoS of each).
inline constexpr const char* kTfTopic = "framegraph/tf";
inline constexpr const char* kTfStaticTopic = "framegraph/tf_static";
inline constexpr const char* kRequestTopic = "framegraph/request";
inline constexpr const char* kReplyTopic = "framegraph/reply";
inline constexpr const char* kPoseTopic = "framegraph/pose";
inline constexpr const char* kStatsTopic = "framegraph/stats";
inline constexpr const char* kPoseStreamsTopic = "framegraph/pose_streams";
/// ROS 2 (rmw_cyclonedds: "rt" + ROS name).
inline constexpr const char* kRosTfTopic = "rt/tf";
inline constexpr const char* kRosTfStaticTopic = "rt/tf_static";

/// Largest number of ops in one request; more gets INVALID_ARGUMENT.
inline constexpr std::uint32_t kMaxBatchOps = 4096;
/// Largest number of transforms in one TransformBatch sample; more is a counted drop.
inline constexpr std::uint32_t kMaxTransformsPerSample = 65536;

/// Depth of a client's request writer history (see RequestWriterQos in topics.cc). A client keeps
/// fewer calls than this in flight per replica (kMaxCallsInFlightPerReplica, client/src/call_engine.h).
inline constexpr std::int32_t kRequestHistory = 64;
/// Depth of the server's reply history per client (replies are keyed by client id): one reply per
/// request in flight, and a client has at most kRequestHistory of those per replica. Kept at that,
/// not more, because Cyclone keeps per-instance history bookkeeping sized by this depth for every
/// client a bucket writer ever answered: at 1024, about 5-7 kB stayed in the server for each
/// client process that came and went; at 64, about 0.4 kB (tests/bench/abuse.sh, docs/service.md).
inline constexpr std::int32_t kReplyHistory = kRequestHistory;

/// QoS of each endpoint kind, in one place so that both sides always agree.
Qos TfWriterQos();          // RELIABLE, VOLATILE, KEEP_LAST 100
Qos TfReaderQos();          // RELIABLE, VOLATILE, KEEP_ALL (ingest must not lose samples)
Qos TfStaticWriterQos();    // RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1
Qos TfStaticReaderQos();    // RELIABLE, TRANSIENT_LOCAL, KEEP_ALL
Qos RosTfWriterQos();       // ROS 2 TransformBroadcaster: KEEP_LAST 100, RELIABLE, VOLATILE, XCDR1
Qos RosTfReaderQos();       // ROS 2 TransformListener
Qos RosTfStaticWriterQos();  // KEEP_LAST 1, RELIABLE, TRANSIENT_LOCAL, XCDR1
Qos RosTfStaticReaderQos();  // KEEP_LAST 100, RELIABLE, TRANSIENT_LOCAL, XCDR1
Qos RequestWriterQos();  // RELIABLE (max_blocking 0), VOLATILE, KEEP_LAST kRequestHistory
Qos RequestReaderQos();
Qos ReplyWriterQos();  // RELIABLE, VOLATILE, KEEP_LAST kReplyHistory (per client instance)
Qos ReplyReaderQos();
/// Pose streams continue from a surviving replica (docs/reliability.md): every replica publishes
/// every stream, OWNERSHIP EXCLUSIVE with its own `strength`, so a reader takes the strongest live
/// writer's samples only. Liveliness is MANUAL_BY_TOPIC with this lease: a server asserts it every
/// kPoseLivelinessAssert (and with each write), so a replica killed or stopped loses its streams to
/// the next strongest within the lease, not its participant's 10 s. (A DEADLINE would not do: a
/// Cyclone reader renews an instance's deadline on the other writers' rejected samples too.)
inline constexpr dds_duration_t kPoseLivelinessLease = DDS_MSECS(250);
inline constexpr dds_duration_t kPoseLivelinessAssert = DDS_MSECS(80);
/// The ownership strength of a replica's pose writer: from its server id (the participant GUID as
/// text), so two replicas practically never tie, and anyone who knows the id can tell the owner.
int32_t PoseWriterStrength(const std::string& server_id);
Qos PoseWriterQos(int32_t strength);  // RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1, EXCLUSIVE, MANUAL_BY_TOPIC
Qos PoseReaderQos();                  // RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 16, EXCLUSIVE
Qos PoseStreamsWriterQos();  // RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1
Qos PoseStreamsReaderQos();  // RELIABLE, TRANSIENT_LOCAL, KEEP_ALL
Qos StatsWriterQos();
Qos StatsReaderQos();

/// Reply partitions: the server writes each client's replies into one of kReplyBuckets partitions,
/// "framegraph.reply.00" to "framegraph.reply.ff", chosen by ReplyBucket(); a client's reply reader
/// subscribes to its own. Both sides compute it from the client's GUID prefix (the client from its
/// participant before its reader exists, the server from the request header).
///
/// Why buckets and not a partition per client: a reply must reach only (about) its client — one
/// shared writer made every reply cost O(clients) sends and deserialisations — but Cyclone 0.10.2
/// keeps ~1.4 kB for every reader or writer ever created, so a writer per client grew the server
/// by that much per client that came and went. With 256 buckets the server creates at most 256
/// reply writers in its life, and a reply reaches the other clients of its bucket only (with 16
/// clients, rarely any), whose reader-side filter drops it unread.
inline constexpr std::uint32_t kReplyBuckets = 256;
/// The partition of each client's key reader (ClientChannel: the entity through which its reply
/// filter asks Cyclone for its key's instance handle). No server writes into it.
inline constexpr const char* kReplyKeyPartition = "framegraph.reply.key";
/// FNV-1a (32 bit) of the 12-byte GUID prefix (client_hi's 8 bytes, then client_lo's upper 4, each
/// most significant first), modulo kReplyBuckets.
std::uint32_t ReplyBucket(const Guid128& client);
/// "framegraph.reply." and ReplyBucket(client) as two lowercase hex digits.
std::string ReplyPartition(const Guid128& client);

/// Request partitions (issue 13): each server replica's request reader subscribes in
/// "framegraph.server." + its participant's GUID prefix (24 lowercase hex digits), and nowhere
/// else. A request written into that partition reaches that one replica only (DDS does not even
/// send it to the others), so each request is answered once and costs one replica's CPU. Clients
/// discover the replicas from the builtin DCPSSubscription topic (readers of framegraph/request in
/// a partition of this form) and keep one request writer per replica (ClientChannel). A client of
/// another DDS implementation that serves one replica only may write into "framegraph.server.*"
/// (a wildcard: with N replicas it then gets N answers per request, the first of which counts).
inline constexpr const char* kServerPartitionPrefix = "framegraph.server.";
/// "framegraph.server." and the 24-hex GUID prefix of `server` (any GUID of the replica's
/// participant: only the prefix counts).
std::string ServerPartition(const Guid128& server);
/// `guid` with its entity id cleared: the participant it belongs to (how replicas are named).
inline Guid128 ParticipantOf(const Guid128& guid) { return Guid128{guid.hi, guid.lo & 0xFFFFFFFF00000000ull}; }
/// The partition names of an endpoint's QoS (empty if it has none, i.e. the default partition).
std::vector<std::string> PartitionsOf(const dds_qos_t* qos);

/// dds_create_topic with the descriptor and name; throws DdsError.
Entity CreateTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor, const char* name);

}  // namespace framegraph::transport
