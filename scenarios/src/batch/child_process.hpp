#pragma once
// Scenario runs in child processes (used by `tune` and `bench material`): a crash, a divergence or a
// hang is that run's failure, never the caller's.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace twinrig::scenarios {

struct ChildOutcome {
  bool started = false;
  bool timed_out = false;
  int status = 0;       ///< waitpid status
  double wall_s = 0.0;
  std::string error;    ///< fork failure
};

/// Runs argv[0] with `argv`, stdout and stderr to `log`, killing it (and its process group) after
/// `timeout_s`. The child gets its own process group and dies with the caller (PR_SET_PDEATHSIG).
ChildOutcome run_child(const std::vector<std::string>& argv, const std::filesystem::path& log, double timeout_s);

/// A run's error from its log: the first "twinrig: " line without the prefix, else the first line.
std::string log_message(const std::filesystem::path& file);

/// Now, in seconds since the Unix epoch (the started / finished stamps of sweep and tuning reports).
double unix_now();

/// The twinrig executable of this process (/proc/self/exe). @throws std::runtime_error.
std::filesystem::path this_executable();

/// One `twinrig run` to do in a child process: the scenario file with its overrides and seed.
struct ChildRun {
  std::filesystem::path scenario;                ///< scenario YAML file
  std::vector<std::filesystem::path> overlays;   ///< --overlay files, in order
  std::vector<std::string> settings;             ///< --set key.path=value, in order
  std::optional<std::uint64_t> seed;             ///< --seed; none: the scenario's own
  std::filesystem::path folder;                  ///< --out; run.log goes here too
  bool record = false;                           ///< --record (footage)
  std::string labels;                            ///< --labels (empty: all)
};

/// How a child run ended. kPassed / kFailed: the run finished and wrote its report (every criterion
/// held / one did not); kError: the run wrote a report with an error (e.g. the simulation diverged) or
/// exited with a status other than 0 and 1; kCrashed: killed by a signal or no readable report;
/// kTimeout: killed at the timeout.
enum class ChildStatus { kPassed, kFailed, kError, kCrashed, kTimeout };

/// "passed", "failed", "error", "crashed", "timeout".
const char* to_string(ChildStatus status);
/// The inverse of to_string. @throws std::invalid_argument for any other text.
ChildStatus child_status_from_string(const std::string& text);

struct ChildRunResult {
  ChildStatus status = ChildStatus::kCrashed;
  std::string reason;                        ///< why the run did not pass (empty when it passed)
  bool has_report = false;                   ///< report.json was read
  std::map<std::string, double> metrics;     ///< from report.json (NaN for null)
  double wall_s = 0.0;                       ///< wall-clock time of the child process, s
};

/// Runs `executable run ...` for `run` in a child process (its own process group, stdout and stderr to
/// folder/run.log), kills it after `timeout_s` and classifies the outcome from its exit status and its
/// report.json. Never throws for anything the child does.
ChildRunResult run_scenario_child(const std::filesystem::path& executable, const ChildRun& run, double timeout_s);

}  // namespace twinrig::scenarios
