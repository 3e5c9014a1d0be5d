// framegraph: the command-line tool. main only lists the subcommands and dispatches; each
// subcommand's logic lives in its own <name>_command.{h,cc}.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "algebra_command.h"
#include "batch_command.h"
#include "convert_command.h"
#include "demo_command.h"
#include "frames_command.h"
#include "lookup_command.h"
#include "monitor_command.h"
#include "publish_command.h"
#include "record_command.h"
#include "replay_command.h"
#include "stats_command.h"

int main(int argc, char** argv) {
  CLI::App app{"framegraph: the command-line tool of the framegraph pose-transform service", "framegraph"};
  app.require_subcommand(1);

  std::vector<std::unique_ptr<framegraph::cli::Command>> commands;
  commands.push_back(std::make_unique<framegraph::cli::BatchCommand>());
  commands.push_back(std::make_unique<framegraph::cli::ConvertCommand>());
  commands.push_back(std::make_unique<framegraph::cli::AlgebraCommand>("rot"));
  commands.push_back(std::make_unique<framegraph::cli::AlgebraCommand>("pose"));
  commands.push_back(std::make_unique<framegraph::cli::LookupCommand>());
  commands.push_back(std::make_unique<framegraph::cli::FramesCommand>());
  commands.push_back(std::make_unique<framegraph::cli::PublishCommand>());
  commands.push_back(std::make_unique<framegraph::cli::MonitorCommand>());
  commands.push_back(std::make_unique<framegraph::cli::StatsCommand>());
  commands.push_back(std::make_unique<framegraph::cli::HealthCommand>());
  commands.push_back(std::make_unique<framegraph::cli::DemoCommand>());
  commands.push_back(std::make_unique<framegraph::cli::RecordCommand>());
  commands.push_back(std::make_unique<framegraph::cli::ReplayCommand>());
  std::vector<CLI::App*> subcommands;
  for (const auto& command : commands) subcommands.push_back(command->Register(app));

  // CLI11 wants the arguments in reverse order. (Building the vector here rather than calling
  // parse(argc, argv) also sidesteps a g++ 12 -Wnull-dereference false positive inside CLI11's
  // own argv copy.)
  std::vector<std::string> args(argv + 1, argv + argc);
  std::reverse(args.begin(), args.end());
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; every usage error prints its message on stderr and exits 2.
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (std::size_t i = 0; i < commands.size(); ++i) {
    if (subcommands[i]->parsed()) return commands[i]->Run();
  }
  return 2;
}
