#pragma once

#include "command.h"
#include "service_flags.h"

namespace framegraph::cli {

/// `framegraph demo`: a robot driving a circle. Frames: map→odom (static, a fixed offset),
/// odom→base_link (dynamic, --rate Hz), base_link→laser and base_link→camera (static sensor
/// mounts), all static ones through one StaticBroadcaster (TRANSIENT_LOCAL).
class DemoCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_;
  double rate_hz_ = 50;
  double radius_m_ = 2.0;
  double speed_mps_ = 0.5;
  double duration_s_ = 0;
};

}  // namespace framegraph::cli
