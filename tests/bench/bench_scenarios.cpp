// Whole-scenario benchmarks, whose figure of merit is the real-time factor: simulated seconds per
// wall-clock second (counter "x_real_time"); and the pneumatic cylinder's step, the manipulator's
// innermost cost.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "calibration/camera_calibration.hpp"
#include "still_scene.hpp"
#include "twinrig/scenarios/runner.hpp"
#include "twinrig/sim/pneumatic_cylinder.hpp"

namespace {
using namespace twinrig;
namespace fs = std::filesystem;

// The manipulator tracking test: physics at 1 kHz, pneumatics, 1 kHz control, no camera. Target >= 20x.
void BM_ManipulatorTracking(benchmark::State& state) {
  const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/manipulator_tracking.yaml");
  const fs::path out = fs::temp_directory_path() / "twinrig_bench_manipulator";
  double sim_time = 0;
  for (auto _ : state) sim_time += scenarios::run_scenario(sc, {out, false, false, std::nullopt}).sim_time_s;
  state.counters["x_real_time"] = benchmark::Counter(sim_time, benchmark::Counter::kIsRate);
  fs::remove_all(out);
}
BENCHMARK(BM_ManipulatorTracking)->Unit(benchmark::kMillisecond)->UseRealTime();

// A squeeze scenario's physics: the hand, the elasto-plastic object, the squeeze controller, 9 s of
// three squeeze-release cycles at a 1 ms step; the camera slowed to one frame so that only physics is
// timed. Target >= 5x real time on one core.
void BM_SqueezePhysics(benchmark::State& state) {
  scenarios::ScenarioOverrides o;
  o.settings = {"camera.rate=0.1"};
  const auto sc = scenarios::load_scenario(fs::path(TWINRIG_SOURCE_DIR) / "scenarios/squeeze_elasto_plastic.yaml", o);
  const fs::path out = fs::temp_directory_path() / "twinrig_bench_squeeze";
  double sim_time = 0;
  for (auto _ : state) sim_time += scenarios::run_scenario(sc, {out, false, false, std::nullopt}).sim_time_s;
  state.counters["x_real_time"] = benchmark::Counter(sim_time, benchmark::Counter::kIsRate);
  fs::remove_all(out);
}
BENCHMARK(BM_SqueezePhysics)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// One 1 ms step() of a cylinder (its RK4 sub-steps of the chamber pressures) under a 2 Hz valve command,
// the slider moving: three of these run per manipulator control period.
void BM_CylinderStep(benchmark::State& state) {
  sim::PneumaticCylinder cylinder{sim::PneumaticCylinderParams{}};
  double x = 0.0, v = 0.0;
  long k = 0;
  for (auto _ : state) {
    cylinder.set_command(5.0 + 3.0 * std::sin(2.0 * M_PI * 2.0 * 1e-3 * static_cast<double>(k++)));
    v = 0.05 * std::sin(2.0 * M_PI * 1e-3 * static_cast<double>(k));
    x = std::clamp(x + 1e-3 * v, -0.2, 0.2);
    cylinder.step(1e-3, x, v);
    benchmark::DoNotOptimize(cylinder.p1());
  }
}
BENCHMARK(BM_CylinderStep)->Unit(benchmark::kMicrosecond);

}  // namespace

// `twinrig calibrate camera` on 40 frames of 640 x 480 (a still twin scene recorded by the twin's Kinect with
// non-default parameters): measurement, both fits and the twin's curves. Target <= 10 s on 2 cores.
void BM_CalibrateCamera(benchmark::State& state) {
  sim::PhotometricConfig truth = sim::photometric_preset("kinect_v1");
  truth.auto_exposure = false, truth.full_well_e = 4000, truth.read_noise_e = 10, truth.channel_response = {0.7, 1.0, 0.45};
  sim::StructuredLightConfig sensor;
  sensor.ir_focal_px = 591;
  const auto frames = test_scenes::record_still(test_scenes::still_scene(640, 480), truth, sensor, 40, 3);
  scenarios::CameraCalibrationParams params;
  params.base_photometric = sim::photometric_preset("kinect_v1");
  params.base_sensor.ir_focal_px = 591;
  for (auto _ : state) benchmark::DoNotOptimize(scenarios::calibrate_camera(frames, params, "bench").colour_worst_bin);
}
BENCHMARK(BM_CalibrateCamera)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

BENCHMARK_MAIN();
