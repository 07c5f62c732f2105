// The twinrig command line. Errors become one clear line on stderr and a non-zero exit status:
// 0 every pass criterion held, 1 a criterion failed or the run failed, 2 bad input or usage.
#include <iostream>

#include "cli/command.hpp"
#include "twinrig/version.hpp"

using namespace twinrig;

int main(int argc, char** argv) {
  CLI::App app{"twinrig: a digital twin of two robot rigs with the real perception and control in the loop"};
  app.set_version_flag("--version", std::string(kVersion) + " (" + kGitDescribe + ")");
  app.require_subcommand(1);

  // In the order `twinrig --help` lists them.
  std::vector<std::pair<std::unique_ptr<cli::Command>, CLI::App*>> commands;
  const auto add = [&](std::unique_ptr<cli::Command> command) {
    CLI::App* sub = command->add(app);
    commands.emplace_back(std::move(command), sub);
  };
  add(cli::run_command());
  add(cli::render_command());
  add(cli::tune_command());
  add(cli::bench_command());
  cli::RigCommands rig;  // replay, characterise, validate (apps/cli)
  cli::add_rig_commands(app, rig, true);
  add(cli::sweep_command());
  add(cli::merge_command());
  add(cli::dataset_command());
  add(cli::calibrate_command());
  add(cli::identify_command());

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    for (auto& [command, sub] : commands)
      if (sub->parsed()) return command->run();
    if (const auto status = cli::run_rig_command(rig, cli::scenario_hooks())) return *status;
  } catch (const std::exception& e) {
    std::cerr << "twinrig: " << e.what() << "\n";
    return 2;
  }
  return 2;
}
