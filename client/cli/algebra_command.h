#pragma once

#include <optional>
#include <string>
#include <vector>

#include "command.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "service_flags.h"

namespace framegraph::cli {

/// What an algebra subcommand was asked, after flag parsing: its values as text, as the user
/// typed them (a REP is KIND then its values, as `convert --from` takes it; a pose is X Y Z then
/// a REP).
struct AlgebraOptions {
  std::string op;                                ///< compose, inverse, apply, slerp, angle, mean, interpolate
  bool poses = false;                            ///< the `pose` family: the values are poses
  std::vector<std::vector<std::string>> items;   ///< -r/--rotation or -p/--pose, each occurrence one
  std::vector<std::string> a;                    ///< -a
  std::vector<std::string> b;                    ///< -b
  std::vector<std::vector<std::string>> vectors; ///< -v/--vector X Y Z
  std::vector<double> t;                         ///< -t
  std::vector<double> weights;                   ///< -w (mean)
  std::string to = "quaternion";
  std::string sequence;
  bool in_degrees = false;
  bool out_degrees = false;
};

/// Builds the core request (the batch contract's op) from `options`; errors are kInvalidArgument
/// and name the flag.
core::Result<core::Request> BuildAlgebraRequest(const AlgebraOptions& options);

/// `framegraph rot OP ...` (rotations: compose, inverse, apply, slerp, angle, mean) or
/// `framegraph pose OP ...` (poses: compose, inverse, interpolate). Each prints the batch
/// contract's reply line (docs/batch.md, "Algebra"), answered by core::Execute here (--local) or
/// by framegraphd (the service flags), which give the same line.
class AlgebraCommand final : public Command {
 public:
  /// `family` is "rot" or "pose".
  explicit AlgebraCommand(std::string family) : family_(std::move(family)) {}
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  std::string family_;
  AlgebraOptions options_;
  bool degrees_ = false;
  bool local_ = false;
  ServiceFlags flags_;
  std::vector<std::pair<std::string, CLI::App*>> ops_;
};

}  // namespace framegraph::cli
