#pragma once

#include "command.h"
#include "service_flags.h"

namespace framegraph::cli {

/// `framegraph stats [--json]`: the server's statistics, from a stats request (the same numbers
/// it publishes at 1 Hz on framegraph/stats, but answered at once instead of waiting a tick).
class StatsCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_;
  bool json_ = false;
};

/// `framegraph health [--timeout S]`: exit 0 only if framegraphd answers a request in time; one
/// line of output either way (stdout when healthy, stderr when not). For container probes.
class HealthCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_;
};

}  // namespace framegraph::cli
