#pragma once

// A CLI subcommand: it adds itself (flags, help) to the top-level CLI11 app, and runs when the user
// picked it. main.cc only lists the commands; each lives in its own <name>_command.{h,cc}.

#include <CLI/CLI.hpp>

namespace framegraph::cli {

/// Contract: Register() is called once, before parsing; it returns the subcommand it added.
/// Run() is called at most once, after a successful parse, only if that subcommand was chosen. It
/// returns the process exit code (0 success, 1 failure, 2 usage) and reports failures on stderr.
/// Non-copyable, non-movable (CLI11 keeps pointers into the command's option fields).
class Command {
 public:
  Command() = default;
  Command(const Command&) = delete;
  Command& operator=(const Command&) = delete;
  virtual ~Command() = default;

  virtual CLI::App* Register(CLI::App& parent) = 0;
  virtual int Run() = 0;
};

}  // namespace framegraph::cli
