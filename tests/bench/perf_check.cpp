// The performance check of CI: the twin's real-time factors and frame times as ratios to a fixed
// reference workload measured in the same process (on every core at once for the device frames, which
// use every core), and a recorded run's time as a ratio to the same run unrecorded, compared with the
// ratios recorded in tests/bench/perf_baseline.txt. A ratio more than its tolerance times its baseline
// fails (2x for the physics, 1.25x for the device frame and the recording's cost); wall-clock limits
// would only say how fast the machine is. A workload past its tolerance is measured again, twice at
// most, and fails only when every round is past it: a real regression stays, a burst of load from a
// neighbour of the VM does not. The recording goes to memory (/dev/shm where there is one): its cost is
// the encoding and the labels, not the machine's disk.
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
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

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

// The reference workload on every hardware thread at once, for workloads that use every core (the
// device frame: llvmpipe's threads and the row pool): load from elsewhere on the machine slows both alike.
double parallel_reference_workload() {
  const unsigned n = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> threads;
  std::vector<double> sinks(n);
  for (unsigned i = 0; i < n; ++i) threads.emplace_back([&sinks, i] { sinks[i] = reference_workload(); });
  for (auto& t : threads) t.join();
  double sum = 0;
  for (double x : sinks) sum += x;
  return sum;
}

struct Workload {
  std::string name;
  std::string what;
  int repetitions;
  std::function<void()> run;
  double tolerance = 2.0;             // the ratio may grow to this times its baseline
  std::function<void()> reference{};  // what `run` is timed against; empty: reference_workload()
};

// Where the workloads write: a folder in memory when the machine has one, else the temporary folder.
fs::path scratch_folder() {
  std::error_code ec;
  const fs::path shm = "/dev/shm";
  const fs::path base = fs::is_directory(shm, ec) && ::access(shm.c_str(), W_OK) == 0 ? shm : fs::temp_directory_path();
  return base / ("twinrig_perf_check_" + std::to_string(::getpid()));
}

std::vector<Workload> workloads(const fs::path& out) {
  std::vector<Workload> w;
  auto manipulator = std::make_shared<scenarios::Scenario>(scenarios::load_scenario(kSource / "scenarios/manipulator_tracking.yaml"));
  w.push_back({"manipulator_tracking", "3.5 s of the tracking test (1 kHz physics, pneumatics, control)", 5,
               [manipulator, out] { scenarios::run_scenario(*manipulator, {out / "m", false, false, std::nullopt}); }});
  scenarios::ScenarioOverrides o;
  o.settings = {"camera.rate=0.1", "duration=3"};
  auto squeeze = std::make_shared<scenarios::Scenario>(scenarios::load_scenario(kSource / "scenarios/squeeze_elasto_plastic.yaml", o));
  w.push_back({"squeeze_physics", "3 s of a squeeze (hand, elasto-plastic object, controller), one frame", 3,
               [squeeze, out] { scenarios::run_scenario(*squeeze, {out / "s", false, false, std::nullopt}); }});
  // The recording's cost: 3 s of the README's recorded run (91 Kinect frames, every label) against the
  // same run unrecorded.
  scenarios::ScenarioOverrides short_squeeze;
  short_squeeze.settings = {"duration=3"};
  auto recorded = std::make_shared<scenarios::Scenario>(scenarios::load_scenario(kSource / "scenarios/squeeze_elasto_plastic.yaml", short_squeeze));
  const auto run_checked = [recorded, out](bool record) {
    fs::remove_all(out / "r");
    const scenarios::Report r = scenarios::run_scenario(*recorded, {out / "r", record});
    if (!r.error.empty()) throw std::runtime_error("recorded_run_cost: " + r.error);
  };
  w.push_back({"recorded_run_cost", "3 s of squeeze_elasto_plastic --record (every label) / the same run unrecorded", 5,
               [run_checked] { run_checked(true); }, 1.25, [run_checked] { run_checked(false); }});
  for (bool shadows : {false, true}) {
    auto world = std::make_shared<sim::MujocoWorld>((kSource / "models/camera_table.xml").string());
    auto camera = std::make_shared<sim::SimulatedRgbdCamera>(*world, bench::xtion_table1_camera(shadows, /*photometric=*/true));
    camera->capture();  // the first frame builds the renderer's buffers
    camera->next();
    w.push_back({shadows ? "device_frame_shadows" : "device_frame", "one 640 x 480 Xtion frame of camera_table, photometric model on", 15,
                 [world, camera] {
                   camera->capture();
                   camera->next();
                 },
                 1.25, [] {
                   volatile double sink = parallel_reference_workload();
                   (void)sink;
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
    const fs::path scratch = scratch_folder();
    std::printf("workloads write under %s\n", scratch.string().c_str());
    int regressions = 0;
    // Each repetition of the workload next to one of the reference, the best of each: load on the
    // machine slows both at the same moments, and the minimum drops the disturbed repetitions.
    const auto measure = [&sink](const Workload& w) {
      double best_work = 1e9, best_reference = 1e9;
      for (int r = 0; r < w.repetitions; ++r) {
        best_reference = std::min(best_reference, w.reference ? seconds(w.reference) : seconds([&] { sink = sink + reference_workload(); }));
        best_work = std::min(best_work, seconds(w.run));
      }
      std::printf("%-22s %9.2f ms  reference %8.2f ms  ratio %7.3f", w.name.c_str(), 1e3 * best_work, 1e3 * best_reference,
                  best_work / best_reference);
      return best_work / best_reference;
    };
    constexpr int kRounds = 3;  // a workload past its tolerance in every one of these fails
    for (const Workload& w : workloads(scratch)) {
      if (record) {
        recorded << w.name << " " << measure(w) << "   # " << w.what << "; fails above " << w.tolerance << "x\n";
        std::printf("\n");
        continue;
      }
      const auto it = baseline.find(w.name);
      if (it == baseline.end()) {
        measure(w);
        std::printf("  (no baseline)\n");
        ++regressions;
        continue;
      }
      for (int round = 1; round <= kRounds; ++round) {
        const double factor = measure(w) / it->second;
        const bool past = factor > w.tolerance;
        std::printf("  baseline %7.3f  x%.2f%s\n", it->second, factor,
                    !past ? "" : round < kRounds ? "  past the tolerance: measured again" : "  REGRESSION");
        if (!past) break;
        if (round == kRounds) ++regressions;
      }
    }
    std::error_code ec;
    fs::remove_all(scratch, ec);
    if (record) {
      std::ofstream(baseline_file) << recorded.str();
      std::printf("wrote %s\n", baseline_file.string().c_str());
      return 0;
    }
    if (regressions) std::printf("%d workload(s) slower than their tolerance of their baseline ratio\n", regressions);
    return regressions ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "perf_check: " << e.what() << "\n";
    return 2;
  }
}
