#pragma once
// One `twinrig` subcommand of the simulator build: its options (CLI11) and what it does. Each lives in
// its own file of cli/; main.cpp lists them. The rig subcommands that build without the simulator
// (replay, characterise, validate) are in apps/cli/.
#include <CLI/CLI.hpp>

#include <memory>
#include <vector>

#include "rig_commands.hpp"

namespace twinrig::scenarios {
struct SlurmOptions;
}

namespace twinrig::cli {

class Command {
 public:
  virtual ~Command() = default;
  /// Adds the subcommand and its options to `app`; keeps the subcommand to ask whether it was parsed.
  virtual CLI::App* add(CLI::App& app) = 0;
  /// Runs the parsed subcommand: its exit status (0 done / passed, 1 a failed criterion or run); throws
  /// on bad input (main turns that into one line and exit status 2).
  virtual int run() = 0;
};

std::unique_ptr<Command> run_command();     // run.cpp
std::unique_ptr<Command> render_command();  // render.cpp
std::unique_ptr<Command> tune_command();    // tune.cpp
std::unique_ptr<Command> bench_command();   // bench.cpp
std::unique_ptr<Command> sweep_command();   // sweep.cpp
std::unique_ptr<Command> merge_command();   // merge.cpp
std::unique_ptr<Command> dataset_command(); // dataset.cpp
std::unique_ptr<Command> calibrate_command(); // calibrate.cpp
std::unique_ptr<Command> identify_command();  // identify.cpp

/// --slurm and the options that need it (sweep.cpp), for the subcommands that submit job arrays;
/// `wait_help` says what --wait does after the jobs. Returns the --slurm flag.
CLI::Option* add_slurm_options(CLI::App& app, bool& slurm, scenarios::SlurmOptions& options, bool& no_submit,
                               const std::string& wait_help);

/// What the rig subcommands take from twin scenarios and twin runs in this build (scenario_hooks.cpp).
ScenarioHooks scenario_hooks();

}  // namespace twinrig::cli
