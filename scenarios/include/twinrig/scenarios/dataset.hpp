#pragma once
// Labelled synthetic datasets: a sweep's runs recorded with their ground truth (docs/footage.md) and
// assembled into one dataset: a BOP dataset whose scenes are the runs, COCO files per split, a manifest
// and a preview mosaic. Runs go through the sweep engine (resumable, shardable). Layout: docs/footage.md.
#include <cstddef>
#include <filesystem>
#include <string>

#include "twinrig/scenarios/sweep.hpp"

namespace twinrig::scenarios {

struct DatasetOptions {
  long long frames = 0;          ///< frames wanted (>= 1): the first runs of the sweep that give as many
  double val_fraction = 0.2;     ///< share of seeds whose runs go to the val split, in [0, 1]
  SweepOptions sweep;            ///< out_dir (required), jobs, shard, timeout; record is set
};

struct DatasetTally {
  std::size_t runs = 0;           ///< runs the dataset takes
  std::size_t frames = 0;         ///< frames of the assembled dataset (0 when a shard left runs missing)
  std::size_t train_frames = 0, val_frames = 0;
  bool assembled = false;         ///< false: runs of other shards are not finished yet
  SweepTally sweep;
};

/// The runs of `sweep` a dataset of `frames` frames takes: the first ones in expansion order whose
/// frame counts (duration x camera rate + 1, from each run's scenario) reach `frames`.
/// @throws ScenarioError when frames < 1, a run's scenario has no camera, or the sweep's runs do not
/// give that many frames (the message says how many they give).
Sweep dataset_runs(const Sweep& sweep, long long frames);

/// Runs what is not done yet (resuming a killed dataset) and, when every run is finished, assembles the
/// dataset in options.sweep.out_dir. @throws ScenarioError for bad options (as dataset_runs, and
/// val_fraction outside [0, 1]), std::runtime_error when the folder cannot be written.
DatasetTally make_dataset(const Sweep& sweep, const DatasetOptions& options);

/// The two sbatch scripts of a dataset on Slurm (writes nothing): the array, whose task i records shard
/// i/N (`twinrig dataset ... --shard i/N`), and the assembly (the same command without --shard, which
/// records any run a task left unfinished and assembles). @throws as dataset_runs, and
/// std::invalid_argument for bad array_tasks / jobs_per_task.
struct DatasetSlurmScripts {
  std::string array, assemble;
};
DatasetSlurmScripts dataset_slurm_scripts(const Sweep& sweep, const DatasetOptions& options, const SlurmOptions& slurm);

/// Writes <out>/slurm/dataset.sbatch and assemble.sbatch, submits the array and then the assembly after
/// it (--dependency=afterany), records <out>/slurm/submit.json (both job ids) and, with `wait`, polls
/// squeue until both have left. @returns 0 when submitted (with wait: assembled), 1 when sbatch failed,
/// the wait timed out or the assembly wrote no manifest.
int submit_dataset_to_slurm(const Sweep& sweep, const DatasetOptions& options, const SlurmOptions& slurm);

}  // namespace twinrig::scenarios
