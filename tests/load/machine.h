#pragma once

// The machine around a run: CPU placement and how busy every core was.
#include <sched.h>

#include <cstdint>
#include <string>
#include <thread>

namespace framegraph::load {

/// Parses a CPU list ("1", "0,2", "0-1") into `set`; false, saying why, on bad syntax or a CPU
/// this machine does not have.
bool ParseCpus(const std::string& text, cpu_set_t* set, std::string* why);

/// How many of the machine's cores were busy (any process) over the middle of a load window, from
/// 10 % into it to 5 % before its end (steady clock): the cost side of a throughput figure.
class MachineBusySampler {
 public:
  MachineBusySampler(std::int64_t start_ns, std::int64_t end_ns);
  ~MachineBusySampler();
  MachineBusySampler(const MachineBusySampler&) = delete;
  MachineBusySampler& operator=(const MachineBusySampler&) = delete;
  /// Waits for the window's end; -1 when it could not be measured.
  double Join();

 private:
  std::thread thread_;
  double busy_cores_ = -1;
};

}  // namespace framegraph::load
