#pragma once
// `twinrig tune`: derivative-free tuning of numeric scenario keys (controller gains, model
// parameters) with NLopt. Every trial is one `twinrig run` in a child process, so a crash, a
// divergence or a hang is that trial's failure, never the tuner's. Algorithm, parallelism,
// objective and outputs: docs/tuning.md.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace twinrig::scenarios {

/// Bad tuning input (a malformed --param, a key that cannot be tuned, a bad budget or objective):
/// the message is one line naming the option and the key. The command line exits with status 2.
struct TuneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One tuned scenario key and its search interval, in the key's own units.
struct TuneParam {
  std::string key;  ///< dotted scenario key, e.g. task.gains.kp
  double lo = 0.0;  ///< lower end of the interval (inclusive)
  double hi = 0.0;  ///< upper end of the interval (inclusive), > lo
};

/// Parses "key=lo:hi" (lo, hi finite numbers, lo < hi).
/// @throws TuneError "--param 'text': what was expected".
TuneParam parse_tune_param(const std::string& text);

/// What `twinrig tune` was asked to do.
struct TuneOptions {
  std::filesystem::path scenario;       ///< scenario YAML file
  std::vector<std::filesystem::path> overlays;  ///< --overlay files applied to every trial, in order
  std::filesystem::path ensemble;       ///< robust tuning's ensemble file (docs/tuning.md); empty: the nominal plant
  std::vector<std::string> params;      ///< "key=lo:hi", one per tuned key, as given on the command line
  long long budget = 60;                ///< trials in all, the baseline included; >= 1
  long long jobs = 0;                   ///< trial processes running at once; 0 = hardware concurrency
  std::string objective;                ///< metric to minimise; empty = sum of value / max over the criteria
  std::filesystem::path out_dir;        ///< empty = renders/<scenario>/tune-<UTC date-time>
  std::optional<std::uint64_t> seed;    ///< scenario seed for the trials and the tuner; default the scenario's
  std::filesystem::path executable;     ///< twinrig binary run for each trial; empty = this process's (/proc/self/exe)
  double trial_timeout_s = 0.0;         ///< s per trial; 0 = automatic (docs/tuning.md)
  bool quiet = false;                   ///< no progress lines on stderr
};

/// Validates the options without running anything: the scenario loads, every --param is well formed,
/// names a key that takes every real number of its interval (checked by loading the scenario with the
/// key set to lo, to hi and to a value inside), the budget is >= 1 and the objective metric exists.
/// @throws TuneError or ScenarioError with a one-line message.
void check_tune_options(const TuneOptions& options);

/// Runs the tuning: the baseline trial (the scenario's own values), a space-filling screening batch
/// and concurrent NLopt local searches, `options.budget` trials in all, at most `options.jobs` at a
/// time. Writes tune_report.json, best_overlay.yaml and trials/<NNNN>/ under the output folder, prints
/// progress on stderr and a summary on stdout.
/// With an ensemble: a nominal tuning (out/nominal/), a robust one scoring every trial on the ensemble's
/// plants (out/robust/), then the scenario's, the nominal-tuned and the robust-tuned values each run on the
/// validation plants (out/validation/); out/tune_report.json compares them, out/best_overlay.yaml is the
/// robust-tuned values.
/// @returns 0 when at least one trial succeeded, 1 when every trial failed.
/// @throws TuneError or ScenarioError for bad input (before any trial runs); std::runtime_error when
///         the output folder cannot be written.
int tune_command(const TuneOptions& options);

}  // namespace twinrig::scenarios
