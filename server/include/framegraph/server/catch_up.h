#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "framegraph.h"
#include "framegraph/transport/client_channel.h"

#include "framegraph/transport/entity.h"

namespace framegraph::server {

/// When a starting replica begins to serve (issue 13; docs/reliability.md, "Readiness").
///
/// A replica that answered from its first moment would answer "unknown frame" for whatever it has
/// not received yet (the statics republished by the other replicas arrive on discovery, a dynamic
/// frame only with its publisher's next sample), and a set it acknowledged before it had matched
/// the other replicas would reach them by luck. So a replica catches up first, and only then makes
/// its request reader, which is what clients discover replicas by (transport::ClientChannel): a
/// replica that is not ready cannot be chosen, and needs no error of its own.
///
/// The peers are the other replicas: the serving ones have a request reader (found as clients find
/// them), the starting ones only their framegraph/stats writer (only replicas write stats). Each
/// serving peer is asked once for its frames (the `frames` op, as any client would). A starting
/// replica is ready when
///  - its replication writers have matched every peer's readers (`reached`), so what it
///    acknowledges reaches each of them, and
///  - it holds every frame each serving peer listed, and
///  - it has found a serving peer, or `discovery` has passed (a lone replica, or replicas all
///    starting at once, wait only that long);
/// or, whatever else, once `max_wait` has passed: a frame a peer still lists whose publisher has
/// gone never arrives, and a replica must not wait for it for ever.
struct CatchUpOptions {
  std::chrono::milliseconds discovery{200};
  std::chrono::milliseconds max_wait{2000};
};

struct PeerState {
  /// The replica's participant GUID with the entity id cleared, as 32 hex digits (ReplicaName).
  std::string server_id;
  /// This replica's replication writers have matched the peer's readers.
  bool reached = false;
  /// The peer serves (has a request reader).
  bool serving = false;
  /// A serving peer's frames, once it has answered the frames request.
  std::optional<std::vector<std::string>> frames;
  /// How many of `frames` this replica does not hold yet (the caller fills it).
  std::size_t missing = 0;
};

enum class CatchUpVerdict {
  kWait,
  kAlone,       ///< no serving peer within the discovery window (every starting peer reached)
  kCaughtUp,    ///< every frame of every serving peer, every peer reached
  kGaveUp,      ///< max_wait passed
};
const char* ToString(CatchUpVerdict v);

/// The rule above, pure. `elapsed`: since the replica started to catch up.
CatchUpVerdict DecideCatchUp(std::chrono::steady_clock::duration elapsed, const std::vector<PeerState>& peers,
                             const CatchUpOptions& options);

/// The DDS side: finds the peers and asks each serving one for its frames. Made for the catch-up
/// and deleted after it, on the starting thread (its reply listener only records the answers).
/// Thread-safety: Peers() from one thread. Non-copyable.
class PeerWatch {
 public:
  explicit PeerWatch(dds_entity_t participant);
  ~PeerWatch();
  PeerWatch(const PeerWatch&) = delete;
  PeerWatch& operator=(const PeerWatch&) = delete;

  /// Every peer discovered now, serving ones with the frames they listed so far (asking, or
  /// asking again after kAskAgain, those that have not answered yet); `reached` and `missing` are
  /// left for the caller.
  std::vector<PeerState> Peers();

 private:
  static constexpr std::chrono::milliseconds kAskAgain{200};
  void OnReply(const framegraph_wire_Reply& reply);

  const std::string own_;
  std::mutex mutex_;  // asked_, listed_ (the reply listener writes them)
  std::map<std::uint64_t, std::string> asked_;                    // request seq -> server id
  std::map<std::string, std::vector<std::string>> listed_;        // server id -> its frames
  std::map<std::string, std::chrono::steady_clock::time_point> last_asked_;
  std::uint64_t next_seq_ = 1;
  transport::Entity topic_;
  transport::Entity stats_reader_;  // its matched writers: every replica, starting or serving
  std::unique_ptr<transport::ClientChannel> channel_;
};

}  // namespace framegraph::server
