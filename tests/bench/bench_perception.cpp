// The material paper's perception per frame (issue 4 targets: level-set tracking <= 2 ms, the whole
// pipeline <= 10 ms): a red box top on a grey table at 1 m with a grey bar (a finger) over it, moving
// one pixel per frame, tracked as in the squeeze task.
#include <benchmark/benchmark.h>

#include "twinrig/perception/contour_dtw.hpp"
#include "twinrig/perception/contour_tracker.hpp"

using namespace twinrig::perception;

namespace {

struct Frame {
  ColourImage rgb;
  DepthImage depth;
};

Frame scene(int left) {
  Frame f{ColourImage(640, 480, 3), DepthImage(640, 480, 1, 1.0f)};
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      const bool box = u >= left && u < left + 126 && v >= 200 && v < 280;
      const bool bar = u >= 300 && u < 324 && v < 235;
      const std::uint8_t c[3] = {static_cast<std::uint8_t>(bar ? 150 : box ? 200 : 128),
                                 static_cast<std::uint8_t>(bar ? 150 : box ? 40 : 128),
                                 static_cast<std::uint8_t>(bar ? 155 : box ? 30 : 120)};
      for (int k = 0; k < 3; ++k) f.rgb.at(u, v, k) = c[k];
      if (box) f.depth.at(u, v) = 0.95f;
      if (bar) f.depth.at(u, v) = 0.90f;
    }
  return f;
}

ContourTrackerParams squeeze_params() {
  ContourTrackerParams p;
  p.selection.pixel_stride = 8;  // as the squeeze scenarios
  return p;
}

// Level-set tracking alone: chroma of the window, log-polar resampling, the two-list evolution.
void BM_LevelSetTracking(benchmark::State& state) {
  const Frame a = scene(257), b = scene(258);
  ContourTracker tracker(squeeze_params());
  tracker.start(a.rgb, a.depth, kinect_v1_intrinsics(), {320, 250});
  bool flip = false;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tracker.track((flip = !flip) ? b.rgb : a.rgb));
  }
}
BENCHMARK(BM_LevelSetTracking)->Unit(benchmark::kMillisecond);

// Everything the squeeze task runs on a frame once the object is selected: tracking, the contour in
// image pixels with sub-pixel edges, occluding edges from depth, the contour sequence, and the
// comparison with the initial contour (DTW, DIST_l, deformation test, score).
void BM_PerceptionPipeline(benchmark::State& state) {
  const Frame a = scene(257), b = scene(258);
  ContourTracker tracker(squeeze_params());
  tracker.start(a.rgb, a.depth, kinect_v1_intrinsics(), {320, 250});
  const ContourSequence initial = order_contour(tracker.contour(), tracker.occluding_edges(a.depth, 0.005));
  bool flip = false;
  for (auto _ : state) {
    const Frame& f = (flip = !flip) ? b : a;
    tracker.track(f.rgb);
    const ContourSequence now = order_contour(tracker.contour(), tracker.occluding_edges(f.depth, 0.005));
    benchmark::DoNotOptimize(compare_contours(initial, now));
  }
}
BENCHMARK(BM_PerceptionPipeline)->Unit(benchmark::kMillisecond);

// The first frame: object selection (PCL RANSAC planes, k-d tree), chroma choice, first segmentation.
void BM_FirstFrame(benchmark::State& state) {
  const Frame a = scene(257);
  for (auto _ : state) {
    ContourTracker tracker(squeeze_params());
    benchmark::DoNotOptimize(tracker.start(a.rgb, a.depth, kinect_v1_intrinsics(), {320, 250}));
  }
}
BENCHMARK(BM_FirstFrame)->Unit(benchmark::kMillisecond);

}  // namespace


// Card recognition (parallel-manipulator paper sec. 3 / 6) on one 640 x 480 Xtion frame of the
// card_recognition scenario (4 cards) against the 12-face database: SURF, matching, RANSAC, checks.
#include <filesystem>

#include "twinrig/perception/card_recognition.hpp"

static void BM_RecogniseCards(benchmark::State& state) {
  const std::filesystem::path src = TWINRIG_SOURCE_DIR;
  const CardDatabase db = CardDatabase::load_folder(src / "models/textures/cards");
  const ColourImage frame = read_colour_image(src / "tests/data/card_frame.png");
  std::size_t found = 0;
  for (auto _ : state) {
    const auto d = recognise_cards(frame, db);
    found = d.size();
    benchmark::DoNotOptimize(d.data());
  }
  state.counters["cards"] = static_cast<double>(found);
}
BENCHMARK(BM_RecogniseCards)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
