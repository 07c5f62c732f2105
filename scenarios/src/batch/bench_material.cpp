#include "batch/bench_material.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "twinrig/scenarios/runner.hpp"
#include "twinrig/scenarios/sweep.hpp"
#include "twinrig/perception/atomic_file.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// The four materials: scenario file stem, class name as the classifier reports it, the paper's rate.
struct MaterialCase {
  const char* file;
  const char* name;
  double paper_pct;
};
constexpr MaterialCase kCases[] = {
    {"squeeze_rigid", "rigid", 100.0},
    {"squeeze_elastic", "elastic", 100.0},
    {"squeeze_elasto_plastic", "elasto-plastic", 100.0},
    {"squeeze_plastic", "plastic", 95.0},
};
constexpr const char* kClasses[] = {"rigid", "elastic", "plastic", "elasto-plastic"};
constexpr double kRunTimeout_s = 900.0;

struct Run {
  int material = 0;
  int repetition = 0;
  std::uint64_t seed = 0;
  std::string folder;      // relative to the output folder
  bool finished = false;   // the run wrote its report (whatever it recognised)
  std::string recognised;  // the voted class, empty if none
  std::vector<std::string> trials;
  std::string error;
  double wall_s = 0;
};

}  // namespace

int bench_material_command(const BenchMaterialOptions& o) {
  if (o.repetitions < 1 || o.repetitions > 10000)
    throw std::invalid_argument("--reps " + std::to_string(o.repetitions) + ": expected 1..10000");
  if (o.jobs < 0 || o.jobs > 256) throw std::invalid_argument("--jobs " + std::to_string(o.jobs) + ": expected 1..256");
  for (const auto& c : kCases)
    if (!fs::exists(o.scenarios_dir / (std::string(c.file) + ".yaml")))
      throw std::invalid_argument((o.scenarios_dir / (std::string(c.file) + ".yaml")).string() +
                                  ": scenario file not found (run from the repository root or pass --scenarios)");
  const fs::path out = o.out_dir.empty() ? fs::path("renders") / "bench_material" / utc_stamp() : o.out_dir;
  fs::create_directories(out);
  const int jobs = o.jobs > 0 ? static_cast<int>(o.jobs) : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  // The experiment is a sweep: the four scenarios x the repetitions' seeds (seed-major, so an
  // interrupted or partial run has covered every material evenly). The sweep file stays beside the
  // results: `twinrig sweep <out>/material.sweep.yaml --out <out>` resumes or repeats it.
  std::ostringstream file;
  file << "# twinrig bench material: " << o.repetitions << " repetitions x 4 materials (Hui et al., sec. IV)\n"
       << "name: bench_material\ngrid:\n  scenario:\n";
  for (const auto& c : kCases) file << "    - " << fs::absolute(o.scenarios_dir / (std::string(c.file) + ".yaml")).string() << "\n";
  file << "seed: " << o.seed << "\nseeds: " << o.repetitions << "\ntimeout: " << kRunTimeout_s << "\n";
  perception::atomic_write_file(out / "material.sweep.yaml", file.str());
  const Sweep sweep = load_sweep(out / "material.sweep.yaml");
  SweepOptions so;
  so.out_dir = out;
  so.jobs = jobs;
  so.executable = o.executable;
  so.quiet = o.quiet;
  const auto t0 = Clock::now();
  run_sweep(sweep, so);
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();

  // The table and the confusion matrix, on top of the sweep's summary.
  nlohmann::json summary;
  {
    std::ifstream in(out / "summary.json");
    summary = nlohmann::json::parse(in);
  }
  std::vector<Run> runs;
  int failed = 0;
  int correct[4] = {0, 0, 0, 0};
  for (const auto& e : summary["runs"]) {
    Run r;
    const std::string stem = fs::path(e["parameters"]["scenario"].get<std::string>()).stem().string();
    for (int m = 0; m < 4; ++m)
      if (stem == kCases[m].file) r.material = m;
    r.seed = e["seed"].get<std::uint64_t>();
    r.repetition = static_cast<int>(r.seed - o.seed);
    r.folder = "runs/" + e["id"].get<std::string>();
    const std::string status = e["status"];
    r.finished = status == "passed" || status == "failed";
    if (!r.finished) r.error = e["reason"].get<std::string>().empty() ? status : e["reason"].get<std::string>();
    if (e["wall_s"].is_number()) r.wall_s = e["wall_s"].get<double>();
    const nlohmann::json& labels = e["labels"];
    if (labels.contains("material.class")) r.recognised = labels["material.class"].get<std::string>();
    for (int t = 1; labels.contains("trial_" + std::to_string(t) + ".class"); ++t)
      r.trials.push_back(labels["trial_" + std::to_string(t) + ".class"].get<std::string>());
    if (!r.finished) ++failed;
    if (r.recognised == kCases[r.material].name) ++correct[r.material];
    runs.push_back(r);
  }

  // Confusion matrix: rows the true material, columns the voted class (or "none").
  std::map<std::string, std::map<std::string, int>> confusion;
  std::map<std::string, std::map<std::string, int>> trial_confusion;
  for (const auto& c : kCases) {
    for (const char* k : kClasses) confusion[c.name][k] = 0, trial_confusion[c.name][k] = 0;
    confusion[c.name]["none"] = 0;
  }
  nlohmann::json jruns = nlohmann::json::array();
  for (const Run& r : runs) {
    const std::string truth = kCases[r.material].name;
    ++confusion[truth][r.recognised.empty() ? "none" : r.recognised];
    for (const auto& t : r.trials) ++trial_confusion[truth][t];
    jruns.push_back({{"material", truth},
                     {"repetition", r.repetition + 1},
                     {"seed", r.seed},
                     {"recognised", r.recognised.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.recognised)},
                     {"trials", r.trials},
                     {"correct", r.recognised == truth},
                     {"error", r.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.error)},
                     {"folder", r.folder},
                     {"wall_s", r.wall_s}});
  }
  nlohmann::json rates = nlohmann::json::object();
  std::cout << "\nRecognition rate over " << o.repetitions << " repetitions x 3 squeeze-release trials (voted), seeds "
            << o.seed << ".." << o.seed + o.repetitions - 1 << ":\n\n";
  std::cout << "  material         twinrig          paper (Hui et al., sec. IV)\n";
  for (int m = 0; m < 4; ++m) {
    const double pct = 100.0 * correct[m] / o.repetitions;
    char buf[160];
    std::snprintf(buf, sizeof buf, "  %-16s %3d/%-3d %5.1f %%   %5.1f %%\n", kCases[m].name, correct[m], o.repetitions, pct,
                  kCases[m].paper_pct);
    std::cout << buf;
    rates[kCases[m].name] = {{"twinrig_pct", pct}, {"paper_pct", kCases[m].paper_pct}, {"correct", correct[m]}};
  }
  std::cout << "\nConfusion (rows: true material; columns: voted class):\n  " << std::string(16, ' ');
  for (const char* k : kClasses) std::printf("%-15s", k), std::fflush(stdout);
  std::cout << "none\n";
  for (const auto& c : kCases) {
    std::printf("  %-16s", c.name);
    for (const char* k : kClasses) std::printf("%-15d", confusion[c.name][k]);
    std::printf("%d\n", confusion[c.name]["none"]);
  }
  std::fflush(stdout);
  nlohmann::json report = {{"experiment", "material recognition (Hui et al., sec. IV)"},
                           {"repetitions", o.repetitions},
                           {"first_seed", o.seed},
                           {"jobs", jobs},
                           {"rates", rates},
                           {"confusion", confusion},
                           {"trial_confusion", trial_confusion},
                           {"runs", jruns},
                           {"failed_runs", failed},
                           {"sweep_summary", "summary.json"},
                           {"wall_s", wall}};
  perception::atomic_write_file(out / "bench_report.json", report.dump(2) + "\n");
  std::cout << "\n" << runs.size() << " runs in " << std::lround(wall) << " s (" << jobs << " at a time) -> "
            << (out / "bench_report.json").string() << "\n";
  return failed == 0 ? 0 : 1;
}

}  // namespace twinrig::scenarios
