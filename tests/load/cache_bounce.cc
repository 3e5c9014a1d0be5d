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
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>

namespace {

[[noreturn]] void Fail(const std::string& what) { throw std::runtime_error(what); }

int ParseInt(std::string_view flag, std::string_view text, int lo, int hi) {
  int v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || v < lo || v > hi) {
    Fail(std::string(flag) + " needs an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" +
         std::string(text) + "'");
  }
  return v;
}

void Pin(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set); rc != 0) {
    Fail("pthread_setaffinity_np(" + std::to_string(cpu) + "): " + std::strerror(rc));
  }
}

struct alignas(64) Line {
  std::atomic<int> turn{0};
};

int Run(int argc, char** argv) {
  const int cpus = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  int a = 0, b = cpus > 1 ? 1 : 0, turns = 200000;
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag = argv[i];
    if (flag == "-h" || flag == "--help") {
      std::puts("framegraph-cache-bounce [--cpus A,B] [--turns N]\n"
                "One cache line written in turns by threads on CPUs A and B; one JSON object on stdout.");
      return 0;
    }
    if (i + 1 >= argc) Fail(std::string(flag) + " needs a value (see --help)");
    const std::string_view value = argv[++i];
    if (flag == "--cpus") {
      const auto comma = value.find(',');
      if (comma == std::string_view::npos) Fail("--cpus needs two CPUs, A,B, got '" + std::string(value) + "'");
      a = ParseInt("--cpus", value.substr(0, comma), 0, cpus - 1);
      b = ParseInt("--cpus", value.substr(comma + 1), 0, cpus - 1);
    } else if (flag == "--turns") {
      turns = ParseInt(flag, value, 1000, 100'000'000);
    } else {
      Fail("unknown option '" + std::string(flag) + "' (see --help)");
    }
  }
  if (a == b) Fail("--cpus needs two different CPUs (this machine has " + std::to_string(cpus) + ")");
  Pin(a);  // before the other thread starts: a failure here leaves nothing running
  Line line;
  std::string other_error;
  std::thread other([&] {
    try {
      Pin(b);
      for (int i = 0; i < turns; ++i) {
        while (line.turn.load(std::memory_order_acquire) != 2 * i + 1) {
        }
        line.turn.store(2 * i + 2, std::memory_order_release);
      }
    } catch (const std::exception& e) {
      other_error = e.what();
      line.turn.store(-1, std::memory_order_release);
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < turns; ++i) {
    line.turn.store(2 * i + 1, std::memory_order_release);
    int seen = 0;
    while ((seen = line.turn.load(std::memory_order_acquire)) != 2 * i + 2) {
      if (seen < 0) break;
    }
    if (seen < 0) break;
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
