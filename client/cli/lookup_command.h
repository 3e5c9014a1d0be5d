#pragma once

#include <ostream>
#include <string>

#include "command.h"
#include "framegraph/core/frame_graph.h"
#include "service_flags.h"

namespace framegraph::cli {

/// Prints X_target_source the way `framegraph lookup` does: direction sentence, stamp and age,
/// translation, quaternion (w x y z), RPY in rad and deg, and the 4×4 matrix.
void PrintPose(const std::string& target, const std::string& source, const core::StampedTransform& X,
               core::TimePoint now, std::ostream& out);

/// `framegraph lookup TARGET SOURCE [--watch [--rate HZ]] [--time T] [--source-time T --fixed F]`.
class LookupCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  /// --mcap FILE: the same lookup, answered from the graph loaded from a recording (no DDS).
  int RunFromRecording(core::TimePoint time, core::TimePoint source_time) const;

  ServiceFlags flags_{.domain = 0, .cyclone_config = {}, .timeout_s = 5.0};
  std::string target_;
  std::string source_;
  bool watch_ = false;
  double rate_hz_ = 1.0;
  double time_s_ = 0;
  double source_time_s_ = 0;
  std::string fixed_;
  long count_ = 0;
  double duration_s_ = 0;
  std::string mcap_;
};

}  // namespace framegraph::cli
