// `twinrig dataset`: a sweep's runs recorded with their ground truth and assembled into one labelled
// dataset (BOP scenes, COCO per split, manifest, preview; docs/footage.md), locally or as a Slurm job
// array and its assembly job.
#include <iostream>

#include "cli/command.hpp"
#include "twinrig/scenarios/dataset.hpp"

namespace twinrig::cli {
namespace {

class Dataset : public Command {
 public:
  CLI::App* add(CLI::App& app) override {
    CLI::App* d = app.add_subcommand("dataset", "A labelled dataset from a sweep's runs: BOP scenes, COCO train / val, manifest, preview");
    d->add_option("sweep", file_, "sweep YAML file: the variations (docs/sweeps.md)")->required();
    d->add_option("--frames", options_.frames, "frames wanted: the sweep's first runs that give as many (required)")->required();
    d->add_option("--out", options_.sweep.out_dir, "dataset folder (required); finished runs there are not redone")->required();
    d->add_option("--val-fraction", options_.val_fraction, "share of the seeds whose runs form the val split (default 0.2)");
    d->add_option("--jobs", options_.sweep.jobs, "runs at once (default: one per hardware thread; with --slurm: per array task, default 1)");
    d->add_option("--shard", shard_, "i/N: only the runs whose index % N == i (assemble afterwards by running again without --shard)");
    d->add_option("--timeout", options_.sweep.timeout_s, "s per run (default: the sweep file's timeout, else 900)");
    d->add_flag("--quiet", options_.sweep.quiet, "no progress lines");
    add_slurm_options(*d, slurm_, slurm_options_, no_submit_, "then report the assembled dataset")->excludes("--shard");
    return d;
  }

  int run() override {
    if (!shard_.empty()) options_.sweep.shard = scenarios::parse_shard(shard_);
    const scenarios::Sweep sweep = scenarios::load_sweep(file_);
    if (slurm_) {
      slurm_options_.submit = !no_submit_;
      slurm_options_.jobs_per_task = options_.sweep.jobs > 0 ? options_.sweep.jobs : 1;
      return scenarios::submit_dataset_to_slurm(sweep, options_, slurm_options_);
    }
    const scenarios::DatasetTally t = scenarios::make_dataset(sweep, options_);
    std::cout << "dataset " << sweep.name << ": " << t.runs << " runs (" << t.sweep.executed << " run now, " << t.sweep.resumed
              << " already done)";
    if (t.assembled)
      std::cout << ", " << t.frames << " frames (" << t.train_frames << " train, " << t.val_frames << " val) -> "
                << (options_.sweep.out_dir / "manifest.json").string() << "\n";
    else
      std::cout << "; runs of other shards are not finished: run again without --shard to assemble\n";
    return 0;
  }

 private:
  std::filesystem::path file_;
  std::string shard_;
  scenarios::DatasetOptions options_;
  bool slurm_ = false, no_submit_ = false;
  scenarios::SlurmOptions slurm_options_;
};

}  // namespace

std::unique_ptr<Command> dataset_command() { return std::make_unique<Dataset>(); }

}  // namespace twinrig::cli
