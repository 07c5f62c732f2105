// One 640x480 RGB-D frame of the camera_table scene: render + read-back, the sensor model, and the
// whole device frame (what SimulatedRgbdCamera::capture does). Targets: <= 15 ms median per frame with
// shadows off, <= 20 ms with shadows on, the photometric model included.
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "bench_cameras.hpp"
#include "twinrig/sim/operator_hand.hpp"
#include "twinrig/sim/simulated_camera.hpp"

namespace {
using namespace twinrig;

const std::string kModel = std::string(TWINRIG_SOURCE_DIR) + "/models/camera_table.xml";

sim::SimulatedCameraConfig xtion_config() { return bench::xtion_table1_camera(/*shadows=*/true); }

void BM_RenderAndReadBack(benchmark::State& state) {
  sim::MujocoWorld world(kModel);
  sim::RenderSettings settings;
  settings.shadows = state.range(0) != 0;
  sim::RgbdRenderer renderer(world, "xtion", xtion_config().intrinsics, settings);
  sim::IdealFrame frame;
  for (auto _ : state) {
    renderer.render(frame);
    benchmark::DoNotOptimize(frame.depth.data.data());
  }
}
BENCHMARK(BM_RenderAndReadBack)->ArgName("shadows")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SensorModel(benchmark::State& state) {
  sim::MujocoWorld world(kModel);
  sim::RgbdRenderer renderer(world, "xtion", xtion_config().intrinsics);
  sim::IdealFrame frame;
  renderer.render(frame);
  perception::DepthImage out;
  std::int64_t i = 0;
  for (auto _ : state) {
    sim::apply_structured_light({}, renderer.intrinsics(), frame.depth, 1, i++, out);
    benchmark::DoNotOptimize(out.data.data());
  }
}
BENCHMARK(BM_SensorModel)->Unit(benchmark::kMillisecond)->UseRealTime();

// The full device frame: render, read-back, the Xtion's photometric colour model (photometric:1, as in
// the scenarios), the structured-light model and the raw 11-bit encoding.
void BM_DeviceFrame(benchmark::State& state) {
  sim::MujocoWorld world(kModel);
  sim::SimulatedRgbdCamera camera(world, bench::xtion_table1_camera(state.range(0) != 0, state.range(1) != 0));
  for (auto _ : state) {
    camera.capture();
    auto f = camera.next();
    benchmark::DoNotOptimize(f->depth_raw.data.data());
  }
}
BENCHMARK(BM_DeviceFrame)
    ->ArgNames({"shadows", "photometric"})
    ->Args({1, 1})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({0, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The device frame with motion blur (the Xtion's model, shadows off): `samples` renders of the states of
// the exposure, i.e. samples - 1 more colour renders. The physics steps between frames are not timed.
void BM_DeviceFrameMotionBlur(benchmark::State& state) {
  sim::MujocoWorld world(kModel);
  auto config = bench::xtion_table1_camera(false, true);
  config.photometric.motion_blur = true;
  config.photometric.motion_blur_samples = static_cast<int>(state.range(0));
  sim::SimulatedRgbdCamera camera(world, config);
  for (auto _ : state) {
    state.PauseTiming();  // the physics steps to the next frame, each state recorded by capture_if_due
    const double due = camera.frames_captured() / config.rate_hz;
    for (world.step(); world.time() + 0.5 * world.timestep() < due; world.step()) camera.capture_if_due();
    state.ResumeTiming();
    camera.capture_if_due();
    auto f = camera.next();
    benchmark::DoNotOptimize(f->depth_raw.data.data());
  }
}
BENCHMARK(BM_DeviceFrameMotionBlur)->ArgName("samples")->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace


// One 640x480 colour frame of the gesture webcam with the operator's hand showing five fingers (the
// skinned hand: mjv_updateScene skins its ~16k vertices on the CPU, then render + read-back). The
// stage file can be changed with TWINRIG_GESTURE_STAGE (e.g. an older hand for comparison).
void BM_GestureFrame(benchmark::State& state) {
  const char* stage = std::getenv("TWINRIG_GESTURE_STAGE");
  sim::MujocoWorld world(stage ? std::string(stage) : std::string(TWINRIG_SOURCE_DIR) + "/models/gesture_stage.xml");
  sim::OperatorHand hand(world);
  perception::CameraIntrinsics k;
  k.width = 640, k.height = 480, k.fx = k.fy = 554.0, k.cx = 319.5, k.cy = 239.5;
  sim::RenderSettings settings;
  settings.shadows = state.range(0) != 0;
  sim::RgbdRenderer renderer(world, "webcam", k, settings);
  hand.show(5, sim::hand_facing_camera(world, "webcam", 0.5, 0.0, -0.04, 0.2), {0.65, 0.45, 0.32});
  sim::IdealFrame frame;
  for (auto _ : state) {
    renderer.render(frame);
    benchmark::DoNotOptimize(frame.colour.data.data());
  }
}
BENCHMARK(BM_GestureFrame)->ArgName("shadows")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
