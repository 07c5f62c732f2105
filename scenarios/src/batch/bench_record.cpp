#include "bench_record.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "twinrig/perception/atomic_file.hpp"
#include "twinrig/scenarios/runner.hpp"

namespace twinrig::scenarios {
namespace fs = std::filesystem;
namespace {

struct Row {
  std::string name;   // the --labels list, or "unrecorded"
  bool record;
  double best_s = 1e300;
  double bytes = 0;
  long long files = 0;
};

// Bytes and files under `dir`, each hard-linked file once.
void folder_size(const fs::path& dir, double& bytes, long long& files) {
  bytes = 0, files = 0;
  std::set<std::pair<dev_t, ino_t>> seen;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    struct stat st;
    if (!e.is_regular_file() || ::stat(e.path().c_str(), &st) != 0) continue;
    if (!seen.insert({st.st_dev, st.st_ino}).second) continue;
    bytes += static_cast<double>(st.st_size);
    ++files;
  }
}

}  // namespace

int bench_record_command(const BenchRecordOptions& o) {
  if (o.repeat < 1) throw std::invalid_argument("--repeat must be at least 1");
  const Scenario sc = load_scenario(o.scenario, o.overrides);
  if (!sc.has_camera) throw ScenarioError(o.scenario.string() + ": the scenario has no camera: nothing to record");
  const fs::path out = o.out_dir.empty() ? fs::path("renders") / "bench_record" / utc_stamp() : o.out_dir;
  std::vector<Row> rows = {{"unrecorded", false}, {"all", true},  {"tum", true},        {"tum,previews", true},
                           {"masks", true},       {"full_masks", true}, {"coco", true}, {"tum,bop", true}};
  int failures = 0;
  double sim_s = 0;
  const bool progress = ::isatty(STDERR_FILENO);
  for (int r = 0; r < o.repeat; ++r)
    for (Row& row : rows) {
      const fs::path folder = out / (row.name == "unrecorded" ? "unrecorded" : row.name);
      fs::remove_all(folder);
      RunOptions opt(folder, row.record);
      if (row.record) opt.labels = RecordLabels::parse(row.name);
      if (progress)
        std::cerr << "\rbench record: repetition " << r + 1 << " / " << o.repeat << ", " << row.name << "            " << std::flush;
      const auto t0 = std::chrono::steady_clock::now();
      const Report report = run_scenario(sc, opt);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!report.error.empty()) {
        std::cerr << "\n" << row.name << ": " << report.error << "\n";
        ++failures;
      }
      sim_s = report.sim_time_s;
      row.best_s = std::min(row.best_s, s);
      if (r + 1 == o.repeat) folder_size(folder, row.bytes, row.files);
    }
  if (progress) std::cerr << "\n";

  const double base = rows[0].best_s;
  nlohmann::ordered_json doc;
  doc["scenario"] = o.scenario.string();
  doc["simulated_s"] = sim_s;
  doc["repeat"] = o.repeat;
  doc["rows"] = nlohmann::ordered_json::array();
  std::printf("%s, %.1f s simulated, best of %d\n", sc.name.c_str(), sim_s, o.repeat);
  std::printf("%-14s %9s %7s %9s %10s %9s\n", "labels", "wall s", "ratio", "extra s", "MB / sim s", "files");
  for (const Row& row : rows) {
    const double mb_per_s = sim_s > 0 ? row.bytes / 1e6 / sim_s : 0;
    std::printf("%-14s %9.2f %7.2f %9.2f %10.2f %9lld\n", row.name.c_str(), row.best_s, row.best_s / base, row.best_s - base, mb_per_s,
                row.files);
    doc["rows"].push_back({{"labels", row.name}, {"wall_s", row.best_s}, {"ratio", row.best_s / base}, {"extra_s", row.best_s - base},
                           {"bytes", row.bytes}, {"files", row.files}, {"mb_per_simulated_s", mb_per_s}});
  }
  perception::atomic_write_file(out / "bench_record.json", doc.dump(2) + "\n");
  std::printf("-> %s\n", (out / "bench_record.json").string().c_str());
  return failures ? 1 : 0;
}

}  // namespace twinrig::scenarios
