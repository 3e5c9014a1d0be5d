#pragma once

#include <string>

#include "command.h"
#include "service_flags.h"

namespace framegraph::cli {

/// `framegraph replay FILE.mcap [--rate X] [--loop] [--start S]`: publishes a recording back on
/// its DDS topics at its recorded pace, statics first and kept available (docs/recording.md).
class ReplayCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_{.domain = 0, .cyclone_config = {}, .timeout_s = 2.0};
  std::string file_;
  double rate_ = 1.0;
  bool loop_ = false;
  double start_s_ = 0;
};

}  // namespace framegraph::cli
