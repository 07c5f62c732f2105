#pragma once
// Runs one scenario headless: the runner owns the clock, steps physics, triggers the camera at its
// rate, feeds frames to the task and scores the run against the simulator's ground truth.
#include <filesystem>
#include <string>
#include <functional>
#include <optional>

#include "twinrig/scenarios/record_labels.hpp"
#include "twinrig/scenarios/report.hpp"
#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

/// Layouts of the footage written with RunOptions::record: TUM (rgb/, depth/, ... preview.avi in the run
/// folder), libfreenect's fakenect dump (fakenect/ in the run folder: INDEX.txt, r-/d- files; Kinect
/// cameras only: 640 x 480 with raw 11-bit depth), or both.
enum class FootageFormat { kTum, kFakenect, kBoth };

struct RunOptions {
  RunOptions() = default;
  RunOptions(std::filesystem::path out, bool record_footage, bool show_progress = false,
             std::optional<std::uint64_t> seed_override = std::nullopt, FootageFormat layouts = FootageFormat::kTum)
      : out_dir(std::move(out)), record(record_footage), progress(show_progress), seed(seed_override), footage(layouts) {}

  std::filesystem::path out_dir;       ///< run folder; report.json, junit.xml and footage go here
  bool record = false;                 ///< write TUM-layout footage and the preview video
  bool progress = false;               ///< progress line on stderr
  std::optional<std::uint64_t> seed;   ///< overrides the scenario's seed
  FootageFormat footage = FootageFormat::kTum;  ///< layouts written when `record`
  RecordLabels labels;                 ///< what a TUM recording writes
};

/// Why `sc`'s camera cannot be recorded in the fakenect layout (not a 640 x 480 raw 11-bit camera),
/// or empty when it can.
std::string fakenect_unsupported(const Scenario& sc);

/// Runs the scenario and writes report.json and junit.xml into options.out_dir, also when the run
/// fails part-way (the error is in the report; footage written so far stays). Sets up the world, the
/// task and the camera before it creates the folder.
/// @throws ScenarioError "scenario: model: ..." when the model does not fit the scenario (a name the task
/// looks up is missing, MuJoCo refuses the file), before anything is written; std::runtime_error when
/// the run folder cannot be written. Never throws for a failure inside the run.
Report run_scenario(Scenario scenario, const RunOptions& options);

/// The present UTC date and time as YYYYMMDD-HHMMSS, for output folder names.
std::string utc_stamp();

/// Default run folder: renders/<scenario>/<UTC date-time>-seed<seed>.
std::filesystem::path default_run_folder(const Scenario& scenario, std::uint64_t seed);

}  // namespace twinrig::scenarios
