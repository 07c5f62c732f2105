// `twinrig bench material`: the material paper's recognition-rate experiment (docs/material.md).
// `twinrig bench record`: what recording each label set costs (docs/benchmarks.md).
#include "batch/bench_material.hpp"
#include "batch/bench_record.hpp"
#include "cli/command.hpp"

namespace twinrig::cli {
namespace {

class Bench : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    CLI::App* bench = app.add_subcommand("bench", "Experiments over many runs");
    bench->require_subcommand(1);
    CLI::App* material = bench->add_subcommand(
        "material", "The material paper's recognition-rate experiment: repetitions x 4 materials x 3 trials, voted");
    material->add_option("--reps", opt_.repetitions, "repetitions per material (default 20, as the paper)");
    material->add_option("--jobs", opt_.jobs, "runs at once (default: one per hardware thread)");
    material->add_option("--seed", opt_.seed, "seed of the first repetition (repetition r uses seed + r; default 1)");
    material->add_option("--scenarios", opt_.scenarios_dir, "folder of squeeze_<material>.yaml (default scenarios)");
    material->add_option("--out", opt_.out_dir, "output folder (default renders/bench_material/<date-time>)");
    record_ = bench->add_subcommand("record", "What recording costs: a scenario unrecorded, with every label set and with each alone");
    record_->add_option("scenario", record_opt_.scenario, "scenario YAML file (default scenarios/squeeze_elasto_plastic.yaml)");
    record_->add_option("--repeat", record_opt_.repeat, "runs of each; the fastest counts (default 3)");
    record_->add_option("--out", record_opt_.out_dir, "output folder (default renders/bench_record/<date-time>)");
    record_->add_option("--overlay", record_opt_.overrides.overlays, "YAML file merged over the scenario (repeatable)");
    record_->add_option("--set", record_opt_.overrides.settings, "override one key: key.path=value (repeatable)");
    return bench;
  }
  int run() override {
    if (record_->parsed()) return scenarios::bench_record_command(record_opt_);
    return scenarios::bench_material_command(opt_);
  }

 private:
  scenarios::BenchMaterialOptions opt_;
  scenarios::BenchRecordOptions record_opt_;
  CLI::App* record_ = nullptr;
};

}  // namespace

std::unique_ptr<Command> bench_command() { return std::make_unique<Bench>(); }

}  // namespace twinrig::cli
