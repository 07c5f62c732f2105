#pragma once
// Sweeps: one engine for many scenario runs. A sweep file names a base scenario and the values of
// scenario keys to run it with (a grid, seeded random draws, seeds); it expands deterministically into
// fully resolved runs, each the base scenario + a list of `key=value` settings (exactly what
// `twinrig run --set` takes) + a seed. Runs execute as child `twinrig run` processes, locally
// (--jobs, --shard) or as a Slurm job array, into one output folder that `merge_sweep` turns into
// summary.json, junit.xml and report.html. Format and layout: docs/sweeps.md.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

/// One swept scenario key and where its values come from.
struct SweepParameter {
  enum class Kind { kGrid, kUniform, kInt, kChoice };
  std::string key;                  ///< dotted scenario key (as for --set), or "scenario" for the base file
  Kind kind = Kind::kGrid;
  std::vector<std::string> values;  ///< grid / choice: each value as YAML text
  double lo = 0.0, hi = 0.0;        ///< uniform: [lo, hi); int: lo..hi inclusive
  int line = 0;                     ///< line in the sweep file (1-based)
};

/// One fully resolved run of a sweep.
struct SweepRun {
  std::size_t index = 0;                          ///< position in the expansion (seed-major)
  std::string id;                                 ///< stable: a hash of scenario, settings, draw and seed
  std::filesystem::path scenario;                 ///< the base scenario file (resolved)
  std::vector<std::string> settings;              ///< every key=value handed to --set (fixed first)
  std::vector<std::pair<std::string, std::string>> parameters;  ///< the swept keys and this run's values
  std::uint64_t seed = 0;
  std::size_t point = 0;                          ///< parameter point; runs of one point differ only in seed
  std::optional<std::size_t> draw;                ///< random draw number, when the sweep has random keys

  /// The overrides `load_scenario` takes for this run.
  ScenarioOverrides overrides() const { return {{}, settings}; }
};

/// A parsed and expanded sweep file.
struct Sweep {
  std::filesystem::path file;                   ///< the sweep file
  std::string name;
  std::uint64_t seed = 1;                       ///< drives the random draws and `seeds: N`
  std::vector<SweepParameter> parameters;       ///< grid keys (file order), then random keys
  std::vector<std::string> fixed;               ///< `set:` key=value applied to every run
  std::vector<std::uint64_t> seeds;             ///< run seeds per point
  std::size_t draws = 0;                        ///< random draws (0: no random keys)
  std::optional<double> timeout_s;              ///< per run, from the file
  std::vector<SweepRun> runs;
};

/// Reads and expands a sweep file. With `validate`, every expanded run is loaded as a scenario first
/// (each swept value on its own, then every run), so a bad key or value is caught before anything runs.
/// @throws ScenarioError "file:line: key: problem" (also for a bad key or value inside a run).
Sweep load_sweep(const std::filesystem::path& file, bool validate = true);

/// Which part of a sweep one worker takes: runs whose index % count == index.
struct Shard {
  int index = 0;  ///< 0 .. count - 1
  int count = 1;
};
/// Parses "i/N" (0 <= i < N). @throws std::invalid_argument "--shard 'text': ...".
Shard parse_shard(const std::string& text);
/// The runs of `shard`, in expansion order.
std::vector<const SweepRun*> shard_runs(const Sweep& sweep, Shard shard);

/// Local execution of a sweep (or of one shard of it).
struct SweepOptions {
  std::filesystem::path out_dir;         ///< empty = renders/sweeps/<name>
  long long jobs = 0;                    ///< runs at once; 0 = hardware concurrency
  Shard shard;
  double timeout_s = 0.0;                ///< per run; 0 = the file's `timeout`, else 900 s
  std::filesystem::path executable;      ///< twinrig binary for the runs; empty = this process's
  bool record = false;                   ///< footage for every run
  std::string labels;                    ///< what it writes (`run --labels`; empty: all)
  bool quiet = false;                    ///< no progress lines
  bool merge = true;                     ///< write summary/junit/html at the end (always skipped for a shard of N > 1)
};

/// What one invocation of run_sweep did.
struct SweepTally {
  std::size_t runs = 0;      ///< runs of this shard
  std::size_t resumed = 0;   ///< already finished in the output folder: not redone
  std::size_t executed = 0;  ///< run now
  std::size_t passed = 0;    ///< of this shard's runs (resumed and executed)
  std::size_t not_passed = 0;
};

/// The output folder of a sweep: `options.out_dir` or renders/sweeps/<name>.
std::filesystem::path sweep_out_dir(const Sweep& sweep, const SweepOptions& options);

/// Writes <out>/sweep.json, the expansion that merge_sweep reads, unless it holds this text already.
void write_sweep_expansion(const Sweep& sweep, const std::filesystem::path& out_dir);

/// Runs the shard's runs that are not finished yet in the output folder, at most `jobs` at a time,
/// each a child `twinrig run` into <out>/runs/<id>/; a crash, an error or a timeout is that run's
/// result (outcome.json), never an exception. Writes <out>/sweep.json (the expansion) first and
/// <out>/shards/shard_<i>_of_<N>.json at the end; merges when the shard is the whole sweep.
/// @throws std::runtime_error when the output folder cannot be written.
SweepTally run_sweep(const Sweep& sweep, const SweepOptions& options);

/// Result of merging an output folder.
struct MergeTally {
  std::size_t runs = 0, passed = 0, not_passed = 0, missing = 0;
};

/// Merges every run of the sweep in `out_dir` (from sweep.json and runs/<id>/) into summary.json,
/// junit.xml and report.html there. Runs not done yet are listed as "missing".
/// @throws std::runtime_error when sweep.json is missing or unreadable.
MergeTally merge_sweep(const std::filesystem::path& out_dir);

/// Slurm submission of a sweep as a job array.
struct SlurmOptions {
  int array_tasks = 1;                    ///< tasks of the array; task i runs --shard i/N
  long long jobs_per_task = 1;            ///< --jobs of each task (and its --cpus-per-task)
  std::string partition;                  ///< empty = the cluster's default
  std::string time_limit;                 ///< sbatch --time; empty = the partition's
  std::vector<std::string> sbatch_args;   ///< more sbatch options, verbatim
  bool submit = true;                     ///< false: only write the script
  bool wait = false;                      ///< wait for the array (squeue polls), then merge
  double poll_s = 2.0;                    ///< squeue interval while waiting, s
  double wait_timeout_s = 30.0 * 24 * 3600;  ///< give up waiting after this, s (the array keeps running)
  std::filesystem::path sbatch = "sbatch";  ///< program names or paths
  std::filesystem::path squeue = "squeue";
};

/// The sbatch script of a sweep's job array (writes nothing).
std::string slurm_script(const Sweep& sweep, const SweepOptions& options, const SlurmOptions& slurm);

/// Writes <out>/sweep.json and <out>/slurm/sweep.sbatch, submits it (sbatch --parsable), records
/// <out>/slurm/submit.json (job id, submission time) and, with `wait`, polls squeue until the array has
/// left the queue and merges. @returns 0 when submitted (with wait: finished and no run missing), 1 when
/// sbatch failed, the wait timed out or runs are missing.
int submit_sweep_to_slurm(const Sweep& sweep, const SweepOptions& options, const SlurmOptions& slurm);

}  // namespace twinrig::scenarios
