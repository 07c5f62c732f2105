// `twinrig tune`: numeric scenario keys tuned with NLopt, one child run per trial (docs/tuning.md).
#include "cli/command.hpp"
#include "tuning/tune.hpp"

namespace twinrig::cli {
namespace {

class Tune : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    CLI::App* tune = app.add_subcommand("tune", "Tune numeric scenario keys (e.g. controller gains) with NLopt, one child run per trial");
    tune->add_option("scenario", opt_.scenario, "scenario YAML file")->required();
    tune->add_option("--param", opt_.params, "key=lo:hi: a numeric key and its interval (repeatable), e.g. task.gains.kp=100:600")
        ->required()
        ->allow_extra_args(false);
    tune->add_option("--overlay", opt_.overlays, "overlay YAML applied to every trial (repeatable), e.g. identified.yaml")
        ->allow_extra_args(false);
    tune->add_option("--ensemble", opt_.ensemble,
                     "robust tuning: the ensemble file of plants every trial is scored on (docs/tuning.md)");
    tune->add_option("--budget", opt_.budget, "trials in all, the baseline included (default 60)");
    tune->add_option("--jobs", opt_.jobs, "trials run at once (default: one per hardware thread)");
    tune->add_option("--objective", opt_.objective, "metric to minimise (default: sum over the criteria of value / max)");
    tune->add_option("--out", opt_.out_dir, "output folder (default renders/<scenario>/tune-<date-time>)");
    tune->add_option("--seed", opt_.seed, "scenario seed of every trial and of the tuner (default: the scenario's)");
    return tune;
  }
  int run() override { return scenarios::tune_command(opt_); }

 private:
  scenarios::TuneOptions opt_;
};

}  // namespace

std::unique_ptr<Command> tune_command() { return std::make_unique<Tune>(); }

}  // namespace twinrig::cli
