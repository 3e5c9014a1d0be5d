#pragma once

// framegraph-load's options: what a run does, as typed values (every choice an enum), and the
// command line that fills them (CLI11; `framegraph-load --help`).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace CLI {
class App;
}

namespace framegraph::load {

/// --server: start framegraphd next to this binary, or use one already on the domain.
enum class ServerMode { kSpawn, kConnect };
/// --client-mode: one child process per client (own Cyclone receive threads, like separate
/// programs), or threads of this process (one Cyclone domain instance, like one container).
enum class ClientMode { kProcesses, kThreads };
/// --api: blocking calls (one in flight per client), or callback-style calls chained from their
/// completions (--pipeline in flight per client).
enum class Api { kSync, kCallback };
/// --mix: what each request asks.
enum class Mix { kLookup, kLookupInterp, kBatch, kConvert, kMixed };

/// The command-line spelling of each value (also what the JSON report and the workers' argv say).
std::string_view ToString(ServerMode v);
std::string_view ToString(ClientMode v);
std::string_view ToString(Api v);
std::string_view ToString(Mix v);

/// The flooding client of a fairness run (--flooder): one extra client that sends requests as
/// fast as the server answers them, `pipeline` in flight, `batch_size` ops each (1: single-op
/// lookups, else a batch of lookups), while the normal clients run as usual.
struct FlooderOptions {
  bool enabled = false;
  int batch_size = 4096;
  int pipeline = 4;
  /// The nice value of the flooder's worker process and all its threads (process client mode).
  /// On a machine with few cores the flooder's own process, which builds 4096-op requests and
  /// checks every result, takes a core by itself; at nice 0 the kernel shares the CPUs between
  /// it and the server, and the figure measures that sharing rather than the server's fairness.
  /// The server still receives, decodes and answers the flooder's requests at its own priority.
  int nice = 19;
};

struct Options {
  ServerMode server = ServerMode::kSpawn;
  int domain = -1;  // -1: spawn claims a free test domain; connect uses 0
  std::string cyclone_config;
  int clients = 1;
  ClientMode client_mode = ClientMode::kProcesses;
  Mix mix = Mix::kLookup;
  int batch_size = 16;
  int frames = 100;
  int depth = 4;
  double publish_hz = 100;
  int publish_batch = 100;
  int publisher_history = 0;  // 0: KEEP_ALL
  bool publisher = true;
  double duration_s = 5;
  std::int64_t requests = 0;
  double rate_hz = 0;
  int timeout_ms = 2000;
  int spin_us = -1;
  Api api = Api::kSync;
  int pipeline = 1;
  std::string server_cpus;  // "" = no affinity; else a list like "1" or "0-1"
  std::string client_cpus;
  double warmup_s = 1.0;
  bool json = false;
  bool check = false;
  std::uint64_t seed = 1;
  std::int64_t t0_ns = 0;
  FlooderOptions flooder;
  /// --via: where the clients' reads go (ClientOptions::via): "dds" (the default), "shm" or
  /// "auto". A spawned server keeps its graph in shared memory unless it is "dds".
  std::string via = "dds";
  // Worker (child process) only: the clients it runs are worker_first .. worker_first+count-1.
  int worker_first = -1;
  int worker_count = 0;
  bool worker_flooder = false;  // this worker is the flooder (it applies FlooderClientOptions)
};

/// Registers every option of `o` on `app` (the text `framegraph-load --help` prints).
void AddOptions(CLI::App& app, Options& o);

/// Parses framegraph-load's command line (args without the program name) into `o`. Returns -1
/// to go on, or the exit code: 0 after --help, 2 after a usage error (printed on stderr).
int ParseCommandLine(const std::string& program, std::vector<std::string> args, Options* o);

/// Combinations the parser alone cannot refuse; "" when `o` is consistent, else the complaint.
std::string Validate(const Options& o);

/// The argv of a worker process (`self` is this binary) running clients [first, first + count) of
/// this run with `o`'s request settings, or, with `flooder`, the flooding client.
std::vector<std::string> WorkerArgs(const std::string& self, const Options& o, int first, int count, bool flooder);

/// `o` with the flooder's settings in place of the normal clients' (mix, batch size, api,
/// pipeline): what the flooding client runs.
Options FlooderClientOptions(const Options& o);

}  // namespace framegraph::load
