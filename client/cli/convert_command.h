#pragma once

#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "command.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"

namespace framegraph::cli {

/// What `framegraph convert` was asked, after flag parsing.
struct ConvertOptions {
  std::vector<std::string> from;  ///< KIND then its values, e.g. {"rpy", "0.1", "0.2", "0.3"}
  std::string to = "all";         ///< a RotationKind name, or "all"
  std::string sequence = "ZYX";   ///< Euler sequence of the output
  bool in_degrees = false;        ///< input angles (euler, rpy, axis_angle) are degrees
  bool out_degrees = false;       ///< output angles (euler, rpy, axis_angle) are degrees
  bool exact = false;             ///< print numbers in full (round-trip) rather than 12 digits
};

/// Builds the input representation from `from`; errors are kInvalidArgument and name the problem.
/// Parses KIND then its values. `flag` names the option the values came from in error texts
/// ("--from" for convert; rot and pose pass their own, e.g. "-r").
core::Result<core::RotationRep> ParseConvertInput(const std::vector<std::string>& from, bool in_degrees,
                                                  std::string_view flag = "--from");

/// Runs the conversion and prints it, labelled, to `out`. Returns the error (for stderr) if any.
core::Status RunConvert(const ConvertOptions& options, std::ostream& out);

/// `framegraph convert --from KIND VALUES... [--to NAME|all] [--sequence SEQ] [--degrees]`.
class ConvertCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ConvertOptions options_;
  bool degrees_ = false;
};

}  // namespace framegraph::cli
