#pragma once

#include <string>

#include "command.h"
#include "service_flags.h"

namespace framegraph::cli {

/// `framegraph record --domain N -o FILE.mcap [--duration S]`: records rt/tf, rt/tf_static,
/// framegraph/tf and framegraph/tf_static into MCAP (docs/recording.md).
class RecordCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_{.domain = 0, .cyclone_config = {}, .timeout_s = 2.0};
  std::string output_;
  double duration_s_ = 0;
  bool overwrite_ = false;
  bool ros_only_ = false;
  double chunk_mb_ = 1.0;
};

}  // namespace framegraph::cli
