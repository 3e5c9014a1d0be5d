#include "run.h"

#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "framegraph/client/client.h"
#include "framegraph/testing/test_domain.h"
#include "checker.h"
#include "clients.h"
#include "clock.h"
#include "cpu_time.h"
#include "machine.h"
#include "publisher.h"
#include "report.h"
#include "server_launcher.h"
#include "worker.h"

namespace framegraph::load {
namespace {

using namespace std::chrono_literals;

// ---- child processes, for the watchdog ----------------------------------------------------------
std::mutex g_pids_mutex;
std::vector<pid_t> g_pids;
void Track(pid_t pid) {
  std::lock_guard lock(g_pids_mutex);
  g_pids.push_back(pid);
}
void Untrack(pid_t pid) {
  std::lock_guard lock(g_pids_mutex);
  g_pids.erase(std::remove(g_pids.begin(), g_pids.end(), pid), g_pids.end());
}

void StartWatchdog(double seconds) {
  std::thread([seconds] {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    std::fprintf(stderr, "framegraph-load: watchdog: run exceeded %.0f s, killing everything\n", seconds);
    KillAllTracked();
    _exit(124);
  }).detach();
}

/// Runs every runner's phase on its own thread; returns their results in runner order.
std::vector<ClientResult> RunPhaseOnThreads(const std::vector<ClientRunner*>& runners, const Phase& phase) {
  std::vector<ClientResult> results(runners.size());
  std::vector<std::thread> threads;
  threads.reserve(runners.size());
  for (std::size_t i = 0; i < runners.size(); ++i) {
    threads.emplace_back([&, i] { results[i] = runners[i]->RunPhase(phase); });
  }
  for (auto& t : threads) t.join();
  return results;
}

ClientResult MergeAll(const std::vector<ClientResult>& parts, std::size_t max_failures) {
  ClientResult all;
  for (const auto& p : parts) all.Merge(p, max_failures);
  return all;
}

ServerCounters CountersOf(const core::StatsSnapshot& s) {
  return ServerCounters{s.server_id, s.transforms_total, s.dropped_samples};
}

/// The clients of a run, as worker processes or as threads of this one, driven phase by phase.
class ClientFleet {
 public:
  virtual ~ClientFleet() = default;
  /// Runs one phase on the normal clients, plus the flooder when `with_flooder`. Returns the
  /// normal clients' results (one entry per client or worker) and sets *flooder.
  virtual std::vector<ClientResult> RunPhase(const Phase& phase, bool with_flooder, ClientResult* flooder) = 0;
  /// Ends the clients; returns the connection failures seen while setting up or ending them.
  virtual std::uint64_t Finish() = 0;
};

class ProcessFleet : public ClientFleet {
 public:
  ProcessFleet(const Options& o) {
    const std::string self = SelfDir() + "/framegraph-load";
    const int total = o.clients + (o.flooder.enabled ? 1 : 0);
    for (int i = 0; i < total; ++i) {
      const bool is_flooder = i == o.clients;
      // At most 8 workers discovering at once: 64 participants joining together on 2 cores flood
      // discovery (SPDP/SEDP are all-to-all) and miss WaitForServer's deadline.
      if (workers_.size() >= 8 && !workers_[workers_.size() - 8].WaitReady()) ++setup_failures_;
      workers_.emplace_back(WorkerArgs(self, o, is_flooder ? o.clients : i, 1, is_flooder));
      Track(workers_.back().pid());
    }
    for (auto& w : workers_) {
      if (!w.ready() && !w.WaitReady()) ++setup_failures_;
    }
    flooder_ = o.flooder.enabled ? 1 : 0;
  }
  ~ProcessFleet() override {
    for (auto& w : workers_) Untrack(w.pid());
  }

  std::vector<ClientResult> RunPhase(const Phase& phase, bool with_flooder, ClientResult* flooder) override {
    const std::size_t normal = workers_.size() - flooder_;
    const std::size_t n = with_flooder ? workers_.size() : normal;
    std::vector<bool> started(n, false);
    for (std::size_t i = 0; i < n; ++i) {
      started[i] = workers_[i].Go(phase);
      if (!started[i]) ++setup_failures_;
    }
    std::vector<ClientResult> results(normal);
    for (std::size_t i = 0; i < n; ++i) {
      ClientResult r;
      if (started[i] && !workers_[i].Collect(&r)) {
        ++setup_failures_;
        std::fprintf(stderr, "framegraph-load: worker %d sent no result\n", static_cast<int>(workers_[i].pid()));
      }
      if (i < normal) {
        results[i] = std::move(r);
      } else if (flooder != nullptr) {
        *flooder = std::move(r);
      }
    }
    return results;
  }

  std::uint64_t Finish() override {
    for (auto& w : workers_) {
      const pid_t pid = w.pid();
      if (!w.Finish()) {
        ++setup_failures_;
        std::fprintf(stderr, "framegraph-load: worker %d failed\n", static_cast<int>(pid));
      }
      Untrack(pid);
    }
    return setup_failures_;
  }

 private:
  std::vector<WorkerProcess> workers_;  // the normal clients, then the flooder
  std::size_t flooder_ = 0;
  std::uint64_t setup_failures_ = 0;
};

class ThreadFleet : public ClientFleet {
 public:
  /// `reuse` (may be null) becomes client 0: a consumer-style run's only client is its control
  /// client too, so that its CPU is that of one participant, as a real consumer's would be.
  ThreadFleet(const Options& o, std::unique_ptr<Client> reuse) : flooder_options_(FlooderClientOptions(o)) {
    if (reuse) clients_.push_back(std::move(reuse));
    while (static_cast<int>(clients_.size()) < o.clients) clients_.push_back(std::make_unique<Client>(MakeClientOptions(o)));
    for (int i = 0; i < o.clients; ++i) {
      runners_.push_back(std::make_unique<ClientRunner>(o, i, *clients_[static_cast<std::size_t>(i)]));
    }
    if (o.flooder.enabled) {
      flooder_client_ = std::make_unique<Client>(MakeClientOptions(o));
      flooder_ = std::make_unique<ClientRunner>(flooder_options_, o.clients, *flooder_client_);
    }
    for (auto& c : clients_) {
      if (!c->WaitForServer(20s)) ++setup_failures_;
    }
    if (flooder_client_ && !flooder_client_->WaitForServer(20s)) ++setup_failures_;
  }

  std::vector<ClientResult> RunPhase(const Phase& phase, bool with_flooder, ClientResult* flooder) override {
    std::vector<ClientRunner*> runners;
    for (auto& r : runners_) runners.push_back(r.get());
    if (with_flooder && flooder_) runners.push_back(flooder_.get());
    std::vector<ClientResult> results = RunPhaseOnThreads(runners, phase);
    if (with_flooder && flooder_) {
      if (flooder != nullptr) *flooder = std::move(results.back());
      results.pop_back();
    }
    return results;
  }

  std::uint64_t Finish() override { return setup_failures_; }

 private:
  Options flooder_options_;  // outlives flooder_, which refers to it
  std::vector<std::unique_ptr<Client>> clients_;
  std::vector<std::unique_ptr<ClientRunner>> runners_;
  std::unique_ptr<Client> flooder_client_;
  std::unique_ptr<ClientRunner> flooder_;
  std::uint64_t setup_failures_ = 0;
};

/// The publisher of a run (none with --no-publisher or --frames 0), started once its writer has
/// matched the server (or after 10 s).
std::unique_ptr<LoadPublisher> StartPublisher(const Options& o, Client& control) {
  if (!o.publisher || o.frames == 0) return nullptr;
  auto publisher = std::make_unique<LoadPublisher>(o, control);
  const auto deadline = Clock::now() + 10s;
  while (!publisher->Matched() && Clock::now() < deadline) std::this_thread::sleep_for(1ms);
  publisher->Start();
  return publisher;
}

/// What the clients did, phase by phase.
struct PhaseOutcome {
  std::vector<ClientResult> normal_by_phase;  // the normal clients' merged result of each phase
  ClientResult flooder;                        // the flooder's (its one phase)
  std::uint64_t setup_failures = 0;
  double busy_cores = -1;
};

/// Runs the phases: one, or for --flooder the normal clients alone and then beside the flooder,
/// each --duration long (or --requests per client); then ends the clients.
PhaseOutcome RunPhases(const Options& o, ClientFleet* fleet) {
  const int phases = o.flooder.enabled ? 2 : 1;
  const std::int64_t per_client_requests =
      o.requests > 0 && o.clients > 0 ? std::max<std::int64_t>(1, o.requests / o.clients) : 0;
  const std::int64_t phase_ns = static_cast<std::int64_t>(o.duration_s * 1e9);
  const std::int64_t first_start_ns = SteadyNs() + 20'000'000;
  std::optional<MachineBusySampler> busy_sampler;  // duration-bounded runs only
  if (o.requests <= 0) busy_sampler.emplace(first_start_ns, first_start_ns + phases * phase_ns);
  PhaseOutcome out;
  for (int p = 0; p < phases; ++p) {
    Phase phase;
    phase.start_ns = p == 0 ? first_start_ns : std::max(first_start_ns + p * phase_ns, SteadyNs() + 20'000'000);
    phase.end_ns = o.requests > 0 ? INT64_MAX / 2 : phase.start_ns + phase_ns;
    phase.max_requests = per_client_requests;
    const bool with_flooder = o.flooder.enabled && p == 1;
    if (fleet != nullptr) {
      out.normal_by_phase.push_back(
          MergeAll(fleet->RunPhase(phase, with_flooder, &out.flooder), RunReport::kMaxReportedFailures));
    } else {
      std::this_thread::sleep_until(SteadyAt(phase.end_ns));
      out.normal_by_phase.emplace_back();
    }
  }
  out.setup_failures = fleet != nullptr ? fleet->Finish() : 0;
  out.busy_cores = busy_sampler ? busy_sampler->Join() : -1;
  return out;
}

/// The server after the run: once the publisher has stopped, waits (up to 5 s) until the server
/// has counted every transform sent, and whether it stayed healthy and the same server.
ServerReport SettleServer(Client& control, const ServerCounters& before, std::uint64_t sent,
                          testing::ServerProcess* server) {
  ServerReport r;
  const auto settle_deadline = Clock::now() + 5s;
  for (;;) {
    auto s = control.Stats(2s);
    r.healthy = s.ok();
    if (!s) break;
    r.transforms = AccountTransforms(sent, before, CountersOf(*s));
    r.errors = s->errors;
    if (r.transforms.Settled(sent) || Clock::now() > settle_deadline) break;
    std::this_thread::sleep_for(20ms);
  }
  if (!r.transforms.consistent) r.healthy = false;
  if (server != nullptr && !server->Running()) r.healthy = false;
  return r;
}

}  // namespace

void KillAllTracked() {
  std::lock_guard lock(g_pids_mutex);
  for (pid_t p : g_pids) kill(p, SIGKILL);
}

int WorkerMain(const Options& given) {
  const Options o = given.worker_flooder ? FlooderClientOptions(given) : given;
  if (given.worker_flooder && given.flooder.nice > 0) {
    // Before any thread starts: Linux applies a nice value per thread, and threads inherit it.
    if (::setpriority(PRIO_PROCESS, 0, given.flooder.nice) != 0) {
      std::fprintf(stderr, "framegraph-load: flooder: setpriority(%d) failed; it runs at nice 0\n", given.flooder.nice);
    }
  }
  WorkerChannel channel;
  std::vector<std::unique_ptr<Client>> clients;
  std::vector<std::unique_ptr<ClientRunner>> runners;
  for (int i = 0; i < o.worker_count; ++i) {
    clients.push_back(std::make_unique<Client>(MakeClientOptions(o)));
    runners.push_back(std::make_unique<ClientRunner>(o, o.worker_first + i, *clients.back()));
  }
  std::uint64_t connect_failures = 0;
  for (auto& c : clients) {
    if (!c->WaitForServer(60s)) ++connect_failures;
  }
  if (!channel.SignalReady()) return 1;
  std::vector<ClientRunner*> all;
  for (auto& r : runners) all.push_back(r.get());
  while (const std::optional<Phase> phase = channel.NextPhase()) {
    ClientResult merged =
        MergeAll(RunPhaseOnThreads(all, *phase), ClientResult::kMaxFailureSamples * static_cast<std::size_t>(o.worker_count));
    merged.counts.connect_failures += std::exchange(connect_failures, 0);  // reported once, with the first phase
    if (!channel.SendResult(merged)) return 1;
  }
  return 0;
}

int Run(Options o) {
  // A worker that dies leaves a pipe without a reader: that must be an error here, not SIGPIPE.
  signal(SIGPIPE, SIG_IGN);
  cpu_set_t client_cpus;
  std::string why;
  if (!o.client_cpus.empty() && !ParseCpus(o.client_cpus, &client_cpus, &why)) {
    std::fprintf(stderr, "framegraph-load: %s\n", why.c_str());
    return 2;
  }

  const bool spawn = o.server == ServerMode::kSpawn;
  // A spawned server gets a domain claimed like the tests' own (tests/testing/test_domain.h), so
  // a run never shares its domain with a test suite or another run on this machine.
  if (o.domain < 0) o.domain = spawn ? testing::TestDomain() : 0;
  // Setup (discovery of up to 64 participants on a busy 2-core VM) + run + teardown, generously.
  const int phases = o.flooder.enabled ? 2 : 1;
  StartWatchdog(60.0 + 2.0 * o.duration_s * phases + 0.5 * o.clients + (o.requests > 0 ? 120.0 : 0.0));

  std::unique_ptr<testing::ServerProcess> server;
  if (spawn) {
    server = SpawnServer(o);
    Track(server->pid());
  }
  const pid_t server_pid = server ? server->pid() : -1;
  if (!o.client_cpus.empty() && sched_setaffinity(0, sizeof client_cpus, &client_cpus) != 0) {
    std::fprintf(stderr, "framegraph-load: sched_setaffinity(%s): %s\n", o.client_cpus.c_str(), std::strerror(errno));
    return 2;
  }

  // Control client: server stats before/after; it also owns the publisher's participant.
  auto control_owner = std::make_unique<Client>(MakeClientOptions(o));
  Client& control = *control_owner;
  if (!control.WaitForServer(30s)) {
    std::fprintf(stderr, "framegraph-load: no server on domain %d\n", o.domain);
    return 2;
  }
  ServerCounters before;
  if (auto s = control.Stats(5s)) before = CountersOf(*s);

  // Stamps on a grid starting at t0 (a round second, so the numbers read well).
  // Given with --t0-ns when another process publishes (or several runs share one publisher).
  if (o.t0_ns == 0) o.t0_ns = (SystemNs() / 1'000'000'000 + 1) * 1'000'000'000;
  std::unique_ptr<LoadPublisher> publisher = StartPublisher(o, control);

  std::unique_ptr<ClientFleet> fleet;
  if (o.clients > 0 || o.flooder.enabled) {
    if (o.client_mode == ClientMode::kProcesses) {
      fleet = std::make_unique<ProcessFleet>(o);
    } else {
      const bool reuse_control = !o.publisher && o.clients > 0;
      fleet = std::make_unique<ThreadFleet>(o, reuse_control ? std::move(control_owner) : nullptr);
    }
  }

  // Let the publisher fill at least the interpolation window's start (0.5 s behind now).
  const std::int64_t pub_ready_ns = o.t0_ns + static_cast<std::int64_t>(o.warmup_s * 1e9);
  if (publisher && SystemNs() < pub_ready_ns) std::this_thread::sleep_for(std::chrono::nanoseconds(pub_ready_ns - SystemNs()));
  const double server_cpu0 = server_pid > 0 ? ReadProcStats(server_pid).cpu_s : 0;
  const double self_cpu0 = CpuSeconds(RUSAGE_SELF);

  const PhaseOutcome outcome = RunPhases(o, fleet.get());

  RunReport report;
  report.options = o;
  report.children_cpu_s = CpuSeconds(RUSAGE_CHILDREN);  // the workers, reaped by RunPhases
  report.self_cpu_s = CpuSeconds(RUSAGE_SELF) - self_cpu0;
  report.busy_cores = outcome.busy_cores;
  const double server_cpu_run = server_pid > 0 ? ReadProcStats(server_pid).cpu_s - server_cpu0 : -1;

  // The publisher stops; then every transform it sent must show up in the server's count.
  if (publisher) {
    publisher->Stop();
    report.publisher = PublisherReport{publisher->sent(), publisher->samples(), publisher->late_ticks(),
                                       publisher->send_errors(), publisher->active_s()};
  }
  report.server = SettleServer(control, before, report.publisher.transforms_sent, server.get());
  const ProcStats server_stats = server_pid > 0 ? ReadProcStats(server_pid) : ProcStats{};
  report.server.cpu_s = server_stats.cpu_s;
  report.server.cpu_s_during_run = server_cpu_run;
  report.server.peak_rss_kb = server_stats.peak_rss_kb;
  if (server) {
    Untrack(server_pid);
    server->Stop();
  }

  ClientResult all = MergeAll(outcome.normal_by_phase, RunReport::kMaxReportedFailures);
  all.Merge(outcome.flooder, RunReport::kMaxReportedFailures);
  all.counts.connect_failures += outcome.setup_failures;
  report.all = Summarise(all);
  report.failures = all.samples_of_failures;
  if (!report.server.transforms.consistent && report.failures.size() < RunReport::kMaxReportedFailures) {
    report.failures.push_back(report.server.transforms.why);
  }
  report.process_total_cpu_s = CpuSeconds(RUSAGE_SELF);
  if (o.flooder.enabled) {
    FairnessReport f;
    f.flooder = o.flooder;
    // In threads mode the flooder shares the process (and its DDS threads): it runs at nice 0.
    if (o.client_mode == ClientMode::kThreads) f.flooder.nice = 0;
    f.phase_s = o.duration_s;
    f.unloaded = Summarise(outcome.normal_by_phase[0]);
    f.loaded = Summarise(outcome.normal_by_phase[1]);
    f.flooder_client = Summarise(outcome.flooder);
    report.fairness = f;
  }

  if (o.json) {
    std::printf("%s\n", ToJson(report).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
  } else {
    PrintTable(report, stdout);
  }
  if (!o.check) return 0;
  const bool pass = Passed(report);
  if (!pass) std::fprintf(stderr, "framegraph-load: CHECK FAILED\n");
  return pass ? 0 : 1;
}

}  // namespace framegraph::load
