// `twinrig sweep`: a sweep file run locally, listed (--list) or submitted as a Slurm job array (docs/sweeps.md).
#include <algorithm>
#include <iomanip>
#include <iostream>

#include "cli/command.hpp"
#include "twinrig/scenarios/record_labels.hpp"
#include "twinrig/scenarios/sweep.hpp"

namespace twinrig::cli {
namespace {

namespace fs = std::filesystem;

class Sweep : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    CLI::App* sweep = app.add_subcommand("sweep", "Run a sweep file (grid, random draws, seeds over one scenario) locally or as a Slurm job array");
    sweep->add_option("sweep", c_.file, "sweep YAML file (docs/sweeps.md)")->required();
    sweep->add_option("--jobs", c_.options.jobs, "runs at once (default: one per hardware thread; with --slurm: per array task, default 1)");
    sweep->add_option("--shard", c_.shard, "i/N: only the runs whose index % N == i (0 <= i < N)");
    sweep->add_option("--out", c_.options.out_dir, "output folder (default renders/sweeps/<name>); finished runs there are not redone");
    sweep->add_option("--timeout", c_.options.timeout_s, "s per run (default: the file's timeout, else 900)");
    sweep->add_flag("--record", c_.options.record, "footage for every run");
    sweep->add_option("--labels", c_.options.labels, std::string("what --record writes (implies it): ") + scenarios::RecordLabels::names());
    sweep->add_flag("--quiet", c_.options.quiet, "no progress lines");
    sweep->add_flag("--list,--dry-run", c_.list, "print the expansion (validated) and run nothing");
    sweep->add_flag("--check", c_.check, "exit status 1 when a run did not pass");
    add_slurm_options(*sweep, c_.slurm, c_.slurm_options, no_submit_, "then merge")->excludes("--shard")->excludes("--list");
    return sweep;
  }

  int run() override {
    c_.slurm_options.submit = !no_submit_;
    if (!c_.options.labels.empty()) {
      try {
        scenarios::RecordLabels::parse(c_.options.labels);  // a bad list is an error before any run
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error("--labels " + c_.options.labels + ": " + e.what());
      }
      c_.options.record = true;
    }
    if (!c_.shard.empty()) c_.options.shard = scenarios::parse_shard(c_.shard);
    const scenarios::Sweep sw = scenarios::load_sweep(c_.file);
    if (c_.list) return list(sw);
    if (c_.slurm) {
      c_.slurm_options.jobs_per_task = c_.options.jobs > 0 ? c_.options.jobs : 1;
      return scenarios::submit_sweep_to_slurm(sw, c_.options, c_.slurm_options);
    }
    const scenarios::SweepTally t = scenarios::run_sweep(sw, c_.options);
    const fs::path out = scenarios::sweep_out_dir(sw, c_.options);
    std::cout << "sweep " << sw.name << ": " << t.runs << " runs (" << t.executed << " run now, " << t.resumed << " already done): " << t.passed
              << " passed, " << t.not_passed << " not passed -> "
              << (c_.options.shard.count == 1 ? (out / "report.html").string() : out.string() + " (merge with: twinrig merge " + out.string() + ")")
              << "\n";
    return c_.check && t.not_passed > 0 ? 1 : 0;
  }

 private:
  // --list: the expansion, validated, and nothing run.
  int list(const scenarios::Sweep& sw) const {
    const auto runs = scenarios::shard_runs(sw, c_.options.shard);
    std::size_t points = 0;
    for (const auto& r : sw.runs) points = std::max(points, r.point + 1);
    std::cout << "sweep " << sw.name << ": " << sw.runs.size() << " runs (" << points << (points == 1 ? " point" : " points") << " x "
              << sw.runs.size() / points << (sw.runs.size() / points == 1 ? " seed" : " seeds") << ")";
    if (c_.options.shard.count > 1) std::cout << ", shard " << c_.options.shard.index << "/" << c_.options.shard.count << ": " << runs.size() << " runs";
    std::cout << "\n";
    for (const auto& s : sw.fixed) std::cout << "  set " << s << "\n";
    for (const auto* r : runs) {
      std::cout << "  " << std::setw(5) << r->index << "  " << r->id << "  seed " << std::left << std::setw(6) << r->seed << std::right;
      for (const auto& [k, v] : r->parameters) std::cout << "  " << k << "=" << v;
      std::cout << "\n";
    }
    return 0;
  }

  struct Options {
    fs::path file;
    scenarios::SweepOptions options;
    std::string shard;
    bool list = false;
    bool check = false;
    bool slurm = false;
    scenarios::SlurmOptions slurm_options;
  } c_;
  bool no_submit_ = false;
};

}  // namespace

CLI::Option* add_slurm_options(CLI::App& app, bool& slurm, scenarios::SlurmOptions& s, bool& no_submit, const std::string& wait_help) {
  CLI::Option* flag = app.add_flag("--slurm", slurm, "submit a Slurm job array (sbatch) of --array-tasks shards");
  for (CLI::Option* o : {app.add_option("--array-tasks", s.array_tasks, "with --slurm: tasks of the array (default 1)"),
                         app.add_flag("--wait", s.wait, "with --slurm: wait for the jobs (squeue polls), " + wait_help),
                         app.add_option("--wait-timeout", s.wait_timeout_s, "with --wait: give up waiting after this many s (default 30 days)"),
                         app.add_option("--partition", s.partition, "with --slurm: sbatch --partition"),
                         app.add_option("--time-limit", s.time_limit, "with --slurm: sbatch --time per task, e.g. 02:00:00"),
                         app.add_option("--sbatch-arg", s.sbatch_args, "with --slurm: one more #SBATCH option (repeatable), e.g. --account=x"),
                         app.add_flag("--no-submit", no_submit, "with --slurm: write the sbatch script(s) and stop")})
    o->needs(flag);
  return flag;
}

std::unique_ptr<Command> sweep_command() { return std::make_unique<Sweep>(); }

}  // namespace twinrig::cli
