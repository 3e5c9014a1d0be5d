#pragma once

#include <optional>
#include <string>

#include "command.h"
#include "framegraph/core/rigid_transform.h"
#include "service_flags.h"

namespace framegraph::cli {

/// The rotation/translation flags of `publish`, as given (unset = not on the command line).
struct PublishFlags {
  std::string parent;
  std::string child;
  double x = 0, y = 0, z = 0;
  std::optional<double> roll, pitch, yaw;
  bool degrees = false;
  std::optional<double> qw, qx, qy, qz;
};

/// Validates the flags and builds X_parent_child. Errors (kInvalidArgument): missing or equal
/// frames, both rotation kinds, a partial quaternion, non-finite values, a zero quaternion.
core::Result<core::RigidTransform> BuildTransform(const PublishFlags& flags);

/// `framegraph publish --parent P --child C [--x --y --z] [--roll --pitch --yaw [--degrees] | --qw
/// --qx --qy --qz] [--static | --rate HZ] [--count N] [--duration S]`.
class PublishCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_;
  PublishFlags pose_;
  bool static_ = false;
  double rate_hz_ = 10;
  long count_ = 0;
  double duration_s_ = 0;
};

}  // namespace framegraph::cli
