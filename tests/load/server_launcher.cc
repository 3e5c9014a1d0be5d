#include "server_launcher.h"

#include <sched.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "machine.h"

namespace framegraph::load {

std::string SelfDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string p(buf, static_cast<std::size_t>(n));
  return p.substr(0, p.rfind('/'));
}

std::unique_ptr<testing::ServerProcess> SpawnServer(const Options& o) {
  std::vector<std::string> extra;
  if (!o.cyclone_config.empty()) extra = {"--cyclone-config", o.cyclone_config};
  if (o.via != "dds") extra.push_back("--shm");  // its own domain: the default instance is free
  // A spawned process inherits the affinity of the thread that spawns it: set it for the spawn
  // only, then restore this thread's own.
  cpu_set_t original, server;
  sched_getaffinity(0, sizeof original, &original);
  if (!o.server_cpus.empty()) {
    std::string why;
    if (!ParseCpus(o.server_cpus, &server, &why)) throw std::runtime_error(why);
    if (sched_setaffinity(0, sizeof server, &server) != 0) {
      throw std::runtime_error("sched_setaffinity(" + o.server_cpus + ") failed");
    }
  }
  const std::string path = SelfDir() + "/framegraphd";
  auto process = std::make_unique<testing::ServerProcess>(path, o.domain, std::move(extra));
  sched_setaffinity(0, sizeof original, &original);
  if (process->pid() <= 0) throw std::runtime_error("cannot start " + path);
  return process;
}

ProcStats ReadProcStats(pid_t pid) {
  ProcStats s;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string content;
  std::getline(stat, content);  // one line
  const auto rp = content.rfind(')');
  if (rp != std::string::npos && rp + 2 <= content.size()) {
    std::istringstream in(content.substr(rp + 2));
    std::vector<std::string> f;
    std::string x;
    while (in >> x) f.push_back(x);
    // After the comm field: state is field 3, utime 14, stime 15 (1-based) -> indices 11, 12 here.
    if (f.size() > 12) {
      const double tck = static_cast<double>(sysconf(_SC_CLK_TCK));
      s.cpu_s = (std::stod(f[11]) + std::stod(f[12])) / tck;
    }
  }
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) s.peak_rss_kb = std::stol(line.substr(6));
  }
  return s;
}

}  // namespace framegraph::load
