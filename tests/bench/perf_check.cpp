// The performance check of CI: the twin's real-time factors and frame times as ratios to a fixed
// reference workload measured in the same process, compared with the ratios recorded in
// tests/bench/perf_baseline.txt. A ratio more than twice its baseline (a 2x slow-down relative to the
// machine's own speed) fails; wall-clock limits would only say how fast the machine is.
//
//   perf_check <baseline file>            check (exit 1 on a regression)
//   perf_check <baseline file> --record   measure and rewrite the baseline file
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

#include "bench_cameras.hpp"
#include "twinrig/scenarios/runner.hpp"

namespace {
using namespace twinrig;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const fs::path kSource = TWINRIG_SOURCE_DIR;

double seconds(const std::function<void()>& f) {
  const auto t0 = Clock::now();
  f();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Fixed single-threaded arithmetic of the twin's kind (dense linear algebra, as MuJoCo's constraint
// solver and the sensor model do): 40 LU solves of a 160 x 160 system.
double reference_workload() {
  Eigen::MatrixXd a(160, 160);
  for (int i = 0; i < 160; ++i)
    for (int j = 0; j < 160; ++j) a(i, j) = 1.0 / (1.0 + i + j) + (i == j ? 2.0 : 0.0);
  Eigen::VectorXd b = Eigen::VectorXd::Ones(160);
  double sink = 0;
  for (int k = 0; k < 40; ++k) {
    a(k % 160, k % 160) += 1e-3;
    sink += a.partialPivLu().solve(b).sum();
  }
  return sink;
}

struct Workload {
  std::string name;
  std::string what;
  int repetitions;
  std::function<void()> run;
};

std::vector<Workload> workloads() {
  std::vector<Workload> w;
  auto manipulator = std::make_shared<scenarios::Scenario>(scenarios::load_scenario(kSource / "scenarios/manipulator_tracking.yaml"));
  const fs::path out = fs::temp_directory_path() / "twinrig_perf_check";
  w.push_back({"manipulator_tracking", "3.5 s of the tracking test (1 kHz physics, pneumatics, control)", 5,
               [manipulator, out] { scenarios::run_scenario(*manipulator, {out / "m", false, false, std::nullopt}); }});
  scenarios::ScenarioOverrides o;
  o.settings = {"camera.rate=0.1", "duration=3"};
  auto squeeze = std::make_shared<scenarios::Scenario>(scenarios::load_scenario(kSource / "scenarios/squeeze_elasto_plastic.yaml", o));
  w.push_back({"squeeze_physics", "3 s of a squeeze (hand, elasto-plastic object, controller), one frame", 3,
               [squeeze, out] { scenarios::run_scenario(*squeeze, {out / "s", false, false, std::nullopt}); }});
  for (bool shadows : {false, true}) {
    auto world = std::make_shared<sim::MujocoWorld>((kSource / "models/camera_table.xml").string());
    auto camera = std::make_shared<sim::SimulatedRgbdCamera>(*world, bench::xtion_table1_camera(shadows, /*photometric=*/true));
    camera->capture();  // the first frame builds the renderer's buffers
    camera->next();
    w.push_back({shadows ? "device_frame_shadows" : "device_frame", "one 640 x 480 Xtion frame of camera_table, photometric model on", 15,
                 [world, camera] {
                   camera->capture();
                   camera->next();
                 }});
  }
  return w;
}

std::map<std::string, double> read_baseline(const fs::path& file) {
  std::map<std::string, double> b;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::string name;
    double ratio = 0;
    if (s >> name >> ratio) b[name] = ratio;
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || (argc == 3 && std::string(argv[2]) != "--record") || argc > 3) {
    std::cerr << "usage: perf_check <baseline file> [--record]\n";
    return 2;
  }
  const fs::path baseline_file = argv[1];
  const bool record = argc == 3;
  try {
    const auto baseline = record ? std::map<std::string, double>{} : read_baseline(baseline_file);
    if (!record && baseline.empty()) {
      std::cerr << baseline_file.string() << ": no baseline ratios (run with --record)\n";
      return 2;
    }
    volatile double sink = reference_workload();  // warm-up
    std::ostringstream recorded;
    recorded << "# perf_check ratios: a workload's best time / the reference workload's best time, same process.\n"
             << "# Rewrite with: build/default/tests/perf_check tests/bench/perf_baseline.txt --record\n";
    int regressions = 0;
    for (const Workload& w : workloads()) {
      // Each repetition of the workload next to one of the reference, the best of each: load on the
      // machine slows both at the same moments, and the minimum drops the disturbed repetitions.
      double best_work = 1e9, best_reference = 1e9;
      for (int r = 0; r < w.repetitions; ++r) {
        best_reference = std::min(best_reference, seconds([&] { sink = sink + reference_workload(); }));
        best_work = std::min(best_work, seconds(w.run));
      }
      const double ratio = best_work / best_reference;
      std::printf("%-22s %9.2f ms  reference %7.2f ms  ratio %7.3f", w.name.c_str(), 1e3 * best_work, 1e3 * best_reference, ratio);
      if (record) {
        recorded << w.name << " " << ratio << "   # " << w.what << "\n";
        std::printf("\n");
        continue;
      }
      const auto it = baseline.find(w.name);
      if (it == baseline.end()) {
        std::printf("  (no baseline)\n");
        ++regressions;
        continue;
      }
      const double factor = ratio / it->second;
      std::printf("  baseline %7.3f  x%.2f%s\n", it->second, factor, factor > 2.0 ? "  REGRESSION (> 2x)" : "");
      if (factor > 2.0) ++regressions;
    }
    if (record) {
      std::ofstream(baseline_file) << recorded.str();
      std::printf("wrote %s\n", baseline_file.string().c_str());
      return 0;
    }
    if (regressions) std::printf("%d workload(s) more than 2x slower than their baseline ratio\n", regressions);
    return regressions ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "perf_check: " << e.what() << "\n";
    return 2;
  }
}
