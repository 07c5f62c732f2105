// `twinrig bench material`: the material paper's recognition-rate experiment (docs/material.md).
#include "batch/bench_material.hpp"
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
    return bench;
  }
  int run() override { return scenarios::bench_material_command(opt_); }

 private:
  scenarios::BenchMaterialOptions opt_;
};

}  // namespace

std::unique_ptr<Command> bench_command() { return std::make_unique<Bench>(); }

}  // namespace twinrig::cli
