#include "machine.h"

#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>

#include "clock.h"

namespace framegraph::load {
namespace {

/// Busy and total jiffies over all CPUs from /proc/stat ("cpu" line). Busy is user + nice +
/// system + irq + softirq; total adds idle, iowait and steal (time the hypervisor gave away).
struct CpuJiffies {
  double busy = 0;
  double total = 0;
};
CpuJiffies ReadCpuJiffies() {
  std::ifstream stat("/proc/stat");
  std::string cpu;
  double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  stat >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal;
  if (!stat || cpu != "cpu") return {};
  return {user + nice + system + irq + softirq, user + nice + system + idle + iowait + irq + softirq + steal};
}

}  // namespace

MachineBusySampler::MachineBusySampler(std::int64_t start_ns, std::int64_t end_ns) {
  const std::int64_t span = end_ns - start_ns;
  thread_ = std::thread([this, from = start_ns + span / 10, to = end_ns - span / 20] {
    std::this_thread::sleep_until(SteadyAt(from));
    const CpuJiffies a = ReadCpuJiffies();
    std::this_thread::sleep_until(SteadyAt(to));
    const CpuJiffies b = ReadCpuJiffies();
    if (b.total > a.total) {
      busy_cores_ = (b.busy - a.busy) / (b.total - a.total) * static_cast<double>(std::thread::hardware_concurrency());
    }
  });
}

MachineBusySampler::~MachineBusySampler() {
  if (thread_.joinable()) thread_.join();
}

double MachineBusySampler::Join() {
  if (thread_.joinable()) thread_.join();
  return busy_cores_;
}

bool ParseCpus(const std::string& text, cpu_set_t* set, std::string* why) {
  CPU_ZERO(set);
  const long n_cpus = sysconf(_SC_NPROCESSORS_ONLN);
  std::istringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    int lo = -1, hi = -1;
    char dash = 0;
    std::istringstream p(part);
    if (!(p >> lo)) lo = -1;
    if (p >> dash) {
      if (dash != '-' || !(p >> hi)) lo = -1;
    } else {
      hi = lo;
    }
    std::string rest;
    if (lo < 0 || hi < lo || (p >> rest) || hi >= n_cpus) {
      *why = "bad CPU list \"" + text + "\" (this machine has CPUs 0-" + std::to_string(n_cpus - 1) + ")";
      return false;
    }
    for (int c = lo; c <= hi; ++c) CPU_SET(static_cast<std::size_t>(c), set);
  }
  if (CPU_COUNT(set) == 0) {
    *why = "empty CPU list";
    return false;
  }
  return true;
}

}  // namespace framegraph::load
