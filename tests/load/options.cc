#include "options.h"

#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace framegraph::load {
namespace {

// Each enum's spellings, in the order --help lists them. ToString and the parser both read these
// tables, so a name cannot be parsed one way and printed another.
template <typename E>
using Names = std::vector<std::pair<std::string, E>>;

const Names<ServerMode>& ServerModeNames() {
  static const Names<ServerMode> names = {{"spawn", ServerMode::kSpawn}, {"connect", ServerMode::kConnect}};
  return names;
}
const Names<ClientMode>& ClientModeNames() {
  static const Names<ClientMode> names = {{"processes", ClientMode::kProcesses}, {"threads", ClientMode::kThreads}};
  return names;
}
const Names<Api>& ApiNames() {
  static const Names<Api> names = {{"sync", Api::kSync}, {"callback", Api::kCallback}};
  return names;
}
const Names<Mix>& MixNames() {
  static const Names<Mix> names = {{"lookup", Mix::kLookup},
                                   {"lookup-interp", Mix::kLookupInterp},
                                   {"batch", Mix::kBatch},
                                   {"convert", Mix::kConvert},
                                   {"mixed", Mix::kMixed}};
  return names;
}

template <typename E>
std::string_view NameOf(const Names<E>& names, E v) {
  for (const auto& [name, value] : names) {
    if (value == v) return name;
  }
  return "?";
}

/// An enum-valued option: only the names in `names` are accepted (CLI11's CheckedTransformer maps
/// each to its value). The help shows "TEXT:{a,b}", as the string options it replaced did.
template <typename E>
CLI::Option* AddEnum(CLI::App& app, const std::string& flag, E& value, const Names<E>& names,
                     const std::string& help) {
  std::string listed = "{";
  for (std::size_t i = 0; i < names.size(); ++i) listed += (i ? "," : "") + names[i].first;
  listed += "}";
  return app.add_option(flag, value, help)
      ->transform(CLI::CheckedTransformer(names).description(listed))
      ->type_name("TEXT");
}

}  // namespace

std::string_view ToString(ServerMode v) { return NameOf(ServerModeNames(), v); }
std::string_view ToString(ClientMode v) { return NameOf(ClientModeNames(), v); }
std::string_view ToString(Api v) { return NameOf(ApiNames(), v); }
std::string_view ToString(Mix v) { return NameOf(MixNames(), v); }

void AddOptions(CLI::App& app, Options& o) {
  AddEnum(app, "--server", o.server, ServerModeNames(), "spawn (start framegraphd next to this binary) or connect");
  app.add_option("--domain", o.domain,
                 "DDS domain id (spawn: default a free id claimed like the tests' own; connect: default 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--cyclone-config", o.cyclone_config, "Cyclone XML for every participant (else CYCLONEDDS_URI / embedded)");
  app.add_option("--clients", o.clients, "concurrent clients, each its own DDS participant")->check(CLI::Range(0, 256));
  AddEnum(app, "--client-mode", o.client_mode, ClientModeNames(), "processes (one child process per client) or threads");
  AddEnum(app, "--mix", o.mix, MixNames(), "lookup|lookup-interp|batch|convert|mixed");
  app.add_option("--batch-size", o.batch_size, "ops per batch request")->check(CLI::Range(1, 4096));
  app.add_option("--frames", o.frames, "frames the publisher streams (0: no publisher)")->check(CLI::Range(0, 100000));
  app.add_option("--depth", o.depth, "links per chain under world")->check(CLI::Range(1, 64));
  app.add_option("--publish-hz", o.publish_hz, "publisher rate")->check(CLI::Range(0.1, 10000.0));
  app.add_option("--publish-batch", o.publish_batch, "transforms per DDS sample")->check(CLI::Range(1, 65536));
  app.add_option("--publisher-history", o.publisher_history, "publisher writer KEEP_LAST depth (0: KEEP_ALL)")
      ->check(CLI::Range(0, 1 << 20));
  app.add_flag("!--no-publisher", o.publisher, "do not publish (another process does; --frames still describes it)");
  app.add_option("--duration", o.duration_s, "seconds of load")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--requests", o.requests, "total requests instead of a duration (split across clients)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 32));
  app.add_option("--rate", o.rate_hz, "per-client request rate in Hz (0: closed loop, as fast as replies come)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--timeout-ms", o.timeout_ms, "per-request timeout")->check(CLI::Range(1, 60000));
  app.add_option("--spin-us", o.spin_us, "client spin before sleeping (-1: the client's default)")
      ->check(CLI::Range(-1, 1000000));
  app.add_option("--via", o.via,
                 "where the clients' reads go: dds, shm (the server's shared-memory segment; with "
                 "--server spawn the server is started with --shm) or auto (docs/shared-memory.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "shm", "dds"}));
  AddEnum(app, "--api", o.api, ApiNames(),
          "sync: blocking calls, the caller waits for each reply; callback: callback-style async calls, "
          "each completion sends the next request (like ddsperf's listener-mode ping)");
  app.add_option("--server-cpus", o.server_cpus, "CPUs of the spawned framegraphd, e.g. 1 (default: no affinity)");
  app.add_option("--client-cpus", o.client_cpus,
                 "CPUs of the clients, the publisher and this process, e.g. 0 (default: no affinity)");
  app.add_option("--pipeline", o.pipeline, "requests in flight per client (--api callback only)")
      ->check(CLI::Range(1, 64));
  app.add_option("--warmup", o.warmup_s, "seconds the publisher runs before the clients start")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--seed", o.seed, "random seed of the request streams");
  app.add_flag("--json", o.json, "one JSON object instead of the table");
  app.add_flag("--check", o.check, "exit 1 unless every reply was right and nothing was lost");
  app.add_option("--t0-ns", o.t0_ns, "publisher's first stamp (ns since the epoch; 0: the next whole second)");
  // Fairness (issue 11 §6): the run gets two phases of --duration each, the normal clients alone
  // and then beside one flooder; the report gives both phases' latencies and the flooder's own.
  app.add_flag("--flooder", o.flooder.enabled,
               "fairness run: --duration with the normal clients alone, then --duration more with one extra "
               "client flooding the server; reports the normal clients' p50/p99 in both phases (unloaded, "
               "loaded) and the flooder's separately (JSON key \"fairness\")");
  app.add_option("--flooder-batch-size", o.flooder.batch_size,
                 "ops per flooder request (1: single-op lookups; default 4096, the server's batch limit)")
      ->check(CLI::Range(1, 4096));
  app.add_option("--flooder-pipeline", o.flooder.pipeline,
                 "flooder requests in flight (callback-style, each completion sends the next; default 4)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--flooder-nice", o.flooder.nice,
                 "nice value of the flooder's own process (--client-mode processes; default 19): its CPU then "
                 "does not compete with the server's and the normal clients', so the figure is the server's "
                 "fairness; 0 shares the CPUs equally")
      ->check(CLI::Range(0, 19));
  app.add_option("--worker-first", o.worker_first)->group("");
  app.add_option("--worker-count", o.worker_count)->group("");
  app.add_flag("--worker-flooder", o.worker_flooder)->group("");
}

int ParseCommandLine(const std::string& program, std::vector<std::string> args, Options* o) {
  CLI::App app{"framegraph-load: concurrent, checked load against framegraphd", program};
  AddOptions(app, *o);
  // CLI11 wants the arguments in reverse order. (Passing a vector rather than argc/argv also
  // sidesteps a g++ 12 -Wnull-dereference false positive inside CLI11's own argv copy.)
  std::reverse(args.begin(), args.end());
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (const std::string why = Validate(*o); !why.empty()) {
    std::fprintf(stderr, "framegraph-load: %s\n", why.c_str());
    return 2;
  }
  return -1;
}

std::string Validate(const Options& o) {
  // Every mix but convert looks up the published frames; with none there is nothing to ask for
  // (the request streams would pick from an empty range).
  if (o.frames == 0 && (o.clients > 0 || o.flooder.enabled) && o.mix != Mix::kConvert) {
    return "--mix " + std::string(ToString(o.mix)) + " needs --frames >= 1 (only --mix convert runs without frames)";
  }
  if (!o.server_cpus.empty() && o.server != ServerMode::kSpawn) {
    return "--server-cpus places the server it spawns; with --server connect, start it under taskset";
  }
  if (o.via != "dds" && o.api == Api::kCallback) {
    return "--via " + o.via + " needs --api sync (callback-style calls always go over DDS)";
  }
  if (o.api == Api::kSync && o.pipeline != 1) {
    return "--pipeline " + std::to_string(o.pipeline) +
           " needs --api callback (a blocking caller has one request in flight)";
  }
  if (o.api == Api::kCallback && o.rate_hz > 0) return "--rate paces blocking calls; use it with --api sync";
  if (o.flooder.enabled && o.requests > 0) {
    return "--flooder runs two phases of --duration each; it cannot be bounded by --requests";
  }
  if (o.flooder.enabled && o.frames == 0) return "--flooder looks up the published frames: it needs --frames >= 1";
  return "";
}

std::vector<std::string> WorkerArgs(const std::string& self, const Options& o, int first, int count, bool flooder) {
  std::vector<std::string> args = {self,
                                   "--server", "connect",
                                   "--domain", std::to_string(o.domain),
                                   "--mix", std::string(ToString(o.mix)),
                                   "--batch-size", std::to_string(o.batch_size),
                                   "--frames", std::to_string(o.frames),
                                   "--depth", std::to_string(o.depth),
                                   "--publish-hz", std::to_string(o.publish_hz),
                                   "--rate", std::to_string(o.rate_hz),
                                   "--timeout-ms", std::to_string(o.timeout_ms),
                                   "--spin-us", std::to_string(o.spin_us),
                                   "--via", o.via,
                                   "--api", std::string(ToString(o.api)),
                                   "--pipeline", std::to_string(o.pipeline),
                                   "--seed", std::to_string(o.seed),
                                   "--t0-ns", std::to_string(o.t0_ns),
                                   "--worker-first", std::to_string(first),
                                   "--worker-count", std::to_string(count)};
  if (!o.cyclone_config.empty()) {
    args.push_back("--cyclone-config");
    args.push_back(o.cyclone_config);
  }
  if (flooder) {
    // The worker applies FlooderClientOptions itself: its pipeline may exceed --pipeline's range.
    for (const std::string& a : {std::string("--flooder-batch-size"), std::to_string(o.flooder.batch_size),
                                 std::string("--flooder-pipeline"), std::to_string(o.flooder.pipeline),
                                 std::string("--flooder-nice"), std::to_string(o.flooder.nice),
                                 std::string("--worker-flooder")}) {
      args.push_back(a);
    }
  }
  return args;
}

Options FlooderClientOptions(const Options& o) {
  Options f = o;
  f.mix = o.flooder.batch_size > 1 ? Mix::kBatch : Mix::kLookup;
  f.batch_size = o.flooder.batch_size;
  f.api = Api::kCallback;
  f.pipeline = o.flooder.pipeline;
  f.rate_hz = 0;
  return f;
}

}  // namespace framegraph::load
