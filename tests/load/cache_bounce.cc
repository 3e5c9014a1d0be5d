// framegraph-cache-bounce: what one cache line costs to move between two CPUs. Two threads,
// pinned to two CPUs, take turns writing one atomic; a turn is one transfer each way. Prints one
// JSON object.
//
//   framegraph-cache-bounce [--cpus A,B] [--turns N]
//
// Why it exists: a blocking call's data crosses CPUs twice (the caller builds the request and the
// call's state, Cyclone's receive thread on the other CPU writes the reply into it), and each
// cache line that crosses costs this much. tests/load/placement.sh prints it beside the round
// trips, and tests/load/perf_notes.md reads them together.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>

#include "args.h"
#include "pin_thread.h"

namespace {

[[noreturn]] void Fail(const std::string& what) { throw std::runtime_error(what); }

struct alignas(64) Line {
  std::atomic<int> turn{0};
};

int Run(int argc, char** argv) {
  const int cpus = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  for (int i = 1; i < argc; ++i) {
    if (std::string_view(argv[i]) == "-h" || std::string_view(argv[i]) == "--help") {
      std::puts("framegraph-cache-bounce [--cpus A,B] [--turns N]\n"
                "One cache line written in turns by threads on CPUs A and B; one JSON object on stdout.");
      return 0;
    }
  }
  framegraph::load::Args args(argc, argv, 1);
  const int turns = args.Int("turns", 200000, 1000, 100'000'000);
  const std::string pair = args.Str("cpus", cpus > 1 ? "0,1" : "0,0");
  if (const std::string error = args.Error(); !error.empty()) Fail(error + " (see --help)");
  const auto comma = pair.find(',');
  if (comma == std::string::npos) Fail("--cpus needs two CPUs, A,B, got '" + pair + "'");
  const auto cpu = [cpus](std::string_view text) {
    const std::optional<int> v = framegraph::load::IntIn(text, 0, cpus - 1);
    if (!v) Fail(framegraph::load::IntInComplaint("cpus", text, 0, cpus - 1));
    return *v;
  };
  const int a = cpu(std::string_view(pair).substr(0, comma)), b = cpu(std::string_view(pair).substr(comma + 1));
  if (a == b) Fail("--cpus needs two different CPUs (this machine has " + std::to_string(cpus) + ")");
  framegraph::load::PinThisThread(a);  // before the other thread starts: a failure here leaves nothing running
  Line line;
  // Its own flag, not a value of the turn counter: the main thread's next store would overwrite
  // a failure written there before it, and then wait forever for a thread that has gone.
  std::atomic<bool> other_failed{false};
  std::string other_error;
  std::thread other([&] {
    try {
      framegraph::load::PinThisThread(b);
      for (int i = 0; i < turns; ++i) {
        while (line.turn.load(std::memory_order_acquire) != 2 * i + 1) {
        }
        line.turn.store(2 * i + 2, std::memory_order_release);
      }
    } catch (const std::exception& e) {
      other_error = e.what();
      other_failed.store(true, std::memory_order_release);
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < turns && !other_failed.load(std::memory_order_acquire); ++i) {
    line.turn.store(2 * i + 1, std::memory_order_release);
    while (line.turn.load(std::memory_order_acquire) != 2 * i + 2 && !other_failed.load(std::memory_order_acquire)) {
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  other.join();
  if (!other_error.empty()) Fail(other_error);
  const double round_trip_ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / turns;
  std::printf("{\"cpus\": [%d, %d], \"turns\": %d, \"round_trip_ns\": %.0f, \"one_way_ns\": %.0f}\n", a, b, turns,
              round_trip_ns, round_trip_ns / 2);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-cache-bounce: %s\n", e.what());
    return 2;
  }
}
