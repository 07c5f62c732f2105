#pragma once
// `twinrig bench material`: the material paper's recognition-rate experiment (Hui et al., sec. IV):
// repetitions x the four materials x three squeeze-release trials voted, each repetition with its own
// seed (object placement, fixation point, lighting, sensor noise), every run a `twinrig run` in a
// child process. Prints the recognition table beside the paper's and writes bench_report.json with
// the confusion matrix.
#include <cstdint>
#include <filesystem>

namespace twinrig::scenarios {

struct BenchMaterialOptions {
  int repetitions = 20;                  ///< per material (the paper: 20)
  long long jobs = 0;                    ///< runs at once; 0 = hardware concurrency
  std::uint64_t seed = 1;                ///< repetition r of every material runs with seed + r
  std::filesystem::path scenarios_dir = "scenarios";  ///< holds squeeze_<material>.yaml
  std::filesystem::path out_dir;         ///< empty = renders/bench_material/<UTC date-time>
  std::filesystem::path executable;      ///< twinrig binary; empty = this process's
  bool quiet = false;                    ///< no progress line
};

/// Runs the experiment. @returns 0 when every run finished (whatever it recognised), 1 when a run
/// failed. @throws std::invalid_argument on bad options or a missing scenario file.
int bench_material_command(const BenchMaterialOptions& options);

}  // namespace twinrig::scenarios
