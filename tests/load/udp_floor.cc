// framegraph-udp-floor: the kernel's UDP round trip on loopback, the floor under ddsperf's and
// framegraph's. Two threads ping-pong one datagram over 127.0.0.1, one on each of two sockets,
// each thread blocked in recv() as Cyclone's receive threads are; optionally pinned to CPUs.
// Prints one JSON object: round-trip percentiles and how long the sender spends inside sendto()
// (on loopback the kernel delivers the datagram and wakes the receiver inside that call).
//
//   framegraph-udp-floor [--round-trips N] [--bytes B] [--ping-cpu C] [--pong-cpu C]
//
// Why it exists: on a VM, a wake-up of a thread on another (idle) vCPU costs several
// microseconds, and DDS round trips pay one per hop. tests/load/placement.sh sets this floor
// beside ddsperf and framegraph under the same CPU placements.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "args.h"
#include "pin_thread.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  int round_trips = 50000;
  int bytes = 120;  // about a framegraph lookup request on the wire
  int ping_cpu = -1;
  int pong_cpu = -1;
};

[[noreturn]] void Fail(const std::string& what) { throw std::runtime_error(what); }

Options Parse(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string_view(argv[i]) == "-h" || std::string_view(argv[i]) == "--help") {
      std::puts("framegraph-udp-floor [--round-trips N] [--bytes B] [--ping-cpu C] [--pong-cpu C]\n"
                "UDP round trips over 127.0.0.1 between two threads; one JSON object on stdout.");
      std::exit(0);
    }
  }
  const int last_cpu = std::max(static_cast<int>(std::thread::hardware_concurrency()), 1) - 1;
  framegraph::load::Args args(argc, argv, 1);
  Options o;
  o.round_trips = args.Int("round-trips", o.round_trips, 100, 10'000'000);
  o.bytes = args.Int("bytes", o.bytes, 1, 1400);
  o.ping_cpu = args.Int("ping-cpu", o.ping_cpu, 0, last_cpu);
  o.pong_cpu = args.Int("pong-cpu", o.pong_cpu, 0, last_cpu);
  if (const std::string error = args.Error(); !error.empty()) Fail(error + " (see --help)");
  return o;
}

void Pin(int cpu) {
  if (cpu >= 0) framegraph::load::PinThisThread(cpu);
}

/// A UDP socket bound to 127.0.0.1 on a port the kernel picks (two runs never collide).
class LoopbackSocket {
 public:
  LoopbackSocket() : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    if (fd_ < 0) Fail(std::string("socket: ") + std::strerror(errno));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) Fail(std::string("bind: ") + std::strerror(errno));
    socklen_t len = sizeof address_;
    if (getsockname(fd_, reinterpret_cast<sockaddr*>(&address_), &len) != 0) {
      Fail(std::string("getsockname: ") + std::strerror(errno));
    }
    // A lost datagram would stall the ping-pong for good: bound every wait instead.
    timeval tv{2, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~LoopbackSocket() { close(fd_); }
  LoopbackSocket(const LoopbackSocket&) = delete;
  LoopbackSocket& operator=(const LoopbackSocket&) = delete;

  void SendTo(const LoopbackSocket& to, const char* data, std::size_t n) const {
    if (sendto(fd_, data, n, 0, reinterpret_cast<const sockaddr*>(&to.address_), sizeof to.address_) !=
        static_cast<ssize_t>(n)) {
      Fail(std::string("sendto: ") + std::strerror(errno));
    }
  }
  void Receive(char* data, std::size_t n) const {
    if (recv(fd_, data, n, 0) < 0) Fail(std::string("recv (2 s without a datagram): ") + std::strerror(errno));
  }

 private:
  int fd_;
  sockaddr_in address_{};
};

double Percentile(std::vector<std::int64_t>& ns, double q) {
  std::sort(ns.begin(), ns.end());
  const auto i = static_cast<std::size_t>(q * static_cast<double>(ns.size() - 1));
  return static_cast<double>(ns[i]) / 1e3;
}

int Run(const Options& o) {
  const LoopbackSocket ping_socket, pong_socket;
  const auto bytes = static_cast<std::size_t>(o.bytes);
  std::string pong_error;
  std::thread pong([&] {
    try {
      Pin(o.pong_cpu);
      std::vector<char> buf(bytes);
      for (int i = 0; i < o.round_trips; ++i) {
        pong_socket.Receive(buf.data(), buf.size());
        pong_socket.SendTo(ping_socket, buf.data(), buf.size());
      }
    } catch (const std::exception& e) {
      pong_error = e.what();
    }
  });
  std::vector<std::int64_t> round_trip_ns, send_ns;
  round_trip_ns.reserve(static_cast<std::size_t>(o.round_trips));
  send_ns.reserve(static_cast<std::size_t>(o.round_trips));
  std::string ping_error;
  try {
    Pin(o.ping_cpu);
    std::vector<char> buf(bytes);
    for (int i = 0; i < o.round_trips; ++i) {
      const auto t0 = Clock::now();
      ping_socket.SendTo(pong_socket, buf.data(), buf.size());
      const auto t1 = Clock::now();
      ping_socket.Receive(buf.data(), buf.size());
      const auto t2 = Clock::now();
      send_ns.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
      round_trip_ns.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(t2 - t0).count());
    }
  } catch (const std::exception& e) {
    ping_error = e.what();
  }
  pong.join();
  if (!ping_error.empty() || !pong_error.empty()) {
    std::fprintf(stderr, "framegraph-udp-floor: %s\n", (!ping_error.empty() ? ping_error : pong_error).c_str());
    return 1;
  }
  // The first tenth warms caches and settles the scheduler's placement: not counted.
  const auto skip = static_cast<std::ptrdiff_t>(round_trip_ns.size() / 10);
  round_trip_ns.erase(round_trip_ns.begin(), round_trip_ns.begin() + skip);
  send_ns.erase(send_ns.begin(), send_ns.begin() + skip);
  const double p50 = Percentile(round_trip_ns, 0.5), p99 = Percentile(round_trip_ns, 0.99);
  std::printf("{\"round_trips\": %zu, \"bytes\": %d, \"ping_cpu\": %d, \"pong_cpu\": %d, \"rt_p50_us\": %.2f, "
              "\"rt_p99_us\": %.2f, \"sendto_p50_us\": %.2f}\n",
              round_trip_ns.size(), o.bytes, o.ping_cpu, o.pong_cpu, p50, p99, Percentile(send_ns, 0.5));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(Parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-udp-floor: %s\n", e.what());
    return 2;
  }
}
