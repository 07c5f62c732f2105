#pragma once
// `twinrig bench record`: what recording costs. One scenario run without footage, then with every label
// set and with each set on its own (`run --labels`), in this process one after the other, each the best
// of --repeat runs; prints each one's wall time, its ratio to the unrecorded run and what it wrote per
// second of simulated time, and writes bench_record.json.
#include <filesystem>

#include "twinrig/scenarios/scenario.hpp"

namespace twinrig::scenarios {

struct BenchRecordOptions {
  std::filesystem::path scenario = "scenarios/squeeze_elasto_plastic.yaml";
  ScenarioOverrides overrides;   ///< --set / --overlay
  int repeat = 3;                ///< runs of each row; the fastest counts
  std::filesystem::path out_dir; ///< empty = renders/bench_record/<UTC date-time>
};

/// @returns 0 when every run passed, 1 when one did not (its error printed).
/// @throws ScenarioError for a bad scenario, std::invalid_argument for repeat < 1.
int bench_record_command(const BenchRecordOptions& options);

}  // namespace twinrig::scenarios
