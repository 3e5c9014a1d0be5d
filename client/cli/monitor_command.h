#pragma once

#include <string>

#include "command.h"
#include "service_flags.h"

namespace framegraph::cli {

/// `framegraph monitor [--duration S] [--interval S]`: per-frame rate and delay (now − stamp,
/// average and maximum), like tf2_monitor, refreshed every --interval.
///
/// It subscribes to framegraph/tf and framegraph/tf_static itself rather than asking the server:
/// the delay tf2_monitor reports is measured when a listener *receives* a sample, which only a
/// subscriber can see (the server's frame list holds stamps, not arrival times), the rate counts
/// every message rather than what survives the server's cache, and the publisher's authority comes
/// with each sample. It also works when no framegraphd is running.
class MonitorCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_;
  double duration_s_ = 0;
  double interval_s_ = 1.0;
  bool once_ = false;
};

}  // namespace framegraph::cli
