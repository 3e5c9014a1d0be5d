#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "command.h"
#include "framegraph/core/frame_graph.h"
#include "service_flags.h"

namespace framegraph::cli {

/// The frame tree as indented text: one line per frame with its parent, kind/rate, sample count,
/// latest stamp and age. Rate = (samples − 1) / (latest − oldest stamp), over the server's cache.
void PrintFrameTree(const std::vector<core::FrameInfo>& frames, core::TimePoint now, std::ostream& out);
/// The same tree as a Graphviz digraph (parent → child edges labelled with rate and age).
std::string FrameTreeDot(const std::vector<core::FrameInfo>& frames, core::TimePoint now);

/// `framegraph frames [--dot [FILE]] [--png FILE]`.
class FramesCommand final : public Command {
 public:
  CLI::App* Register(CLI::App& parent) override;
  int Run() override;

 private:
  ServiceFlags flags_;
  CLI::Option* dot_option_ = nullptr;
  std::string dot_file_;
  std::string png_file_;
};

}  // namespace framegraph::cli
