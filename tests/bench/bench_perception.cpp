// The material paper's perception per frame (targets: level-set tracking <= 2 ms, the whole pipeline
// <= 10 ms): a red box top on a grey table at 1 m with a grey bar (a finger) over it, moving
// one pixel per frame, tracked as in the squeeze task.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "twinrig/perception/contour_dtw.hpp"
#include "twinrig/perception/contour_tracker.hpp"
#include "twinrig/perception/gesture.hpp"
#include "twinrig/perception/object_selection.hpp"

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

// Everything the squeeze task runs on a frame once the object is selected, and the comparison it runs
// at a capture: tracking, the contour in image pixels with sub-pixel edges, occluding edges from depth,
// the 1 px chain (ContourTracker::outline), the contour sequence, and the comparison with the initial
// contour (DTW, DIST_l, deformation test, score).
void BM_PerceptionPipeline(benchmark::State& state) {
  const Frame a = scene(257), b = scene(258);
  ContourTracker tracker(squeeze_params());
  tracker.start(a.rgb, a.depth, kinect_v1_intrinsics(), {320, 250});
  const auto sequence = [&](const DepthImage& depth) {
    const FlaggedContour c = tracker.outline(depth);
    return order_contour(c.points, c.left_out, kOrderedTraversal);
  };
  const ContourSequence initial = sequence(a.depth);
  bool flip = false;
  for (auto _ : state) {
    const Frame& f = (flip = !flip) ? b : a;
    tracker.track(f.rgb);
    const ContourSequence now = sequence(f.depth);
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

// Object selection alone (depth to points, RANSAC planes removed, the cluster at the fixation) on the
// 640x480 depth image, every pixel and every 2nd and 4th (the squeeze scenarios use 8).
void BM_SelectObject(benchmark::State& state) {
  const Frame a = scene(257);
  ObjectSelectionParams p;
  p.pixel_stride = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(select_object(a.depth, kinect_v1_intrinsics(), {320, 250}, p));
}
BENCHMARK(BM_SelectObject)->ArgName("stride")->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

// Finger counting (parallel-manipulator paper sec. 4) on one 640x480 webcam frame: a skin-toned hand
// (palm disc of radius 45 px, three fingers, a forearm out of the image) on a blue backdrop with
// skin-coloured distractor blobs; skin mask, area filter, distance transforms, F_R and the finger rule.
ColourImage hand_frame() {
  ColourImage img(640, 480, 3);
  const double cx = 320, cy = 260, r = 45;
  const auto inside_bar = [](double u, double v, double x0, double y0, double dx, double dy, double length, double half) {
    const double t = (u - x0) * dx + (v - y0) * dy, n = -(u - x0) * dy + (v - y0) * dx;
    return t >= 0 && t <= length && std::abs(n) <= half;
  };
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u) {
      bool skin = (u - cx) * (u - cx) + (v - cy) * (v - cy) <= r * r;
      for (double deg : {-36.0, 0.0, 36.0}) {
        const double a = deg * 3.14159265358979 / 180.0;
        skin = skin || inside_bar(u, v, cx, cy, std::sin(a), -std::cos(a), 3.0 * r, 0.225 * r);
      }
      skin = skin || inside_bar(u, v, cx, cy, 0, 1, 1000, 0.65 * r);
      for (const auto& b : {std::array<int, 3>{60, 60, 12}, {580, 90, 18}, {90, 400, 15}, {560, 420, 10}})
        skin = skin || (u - b[0]) * (u - b[0]) + (v - b[1]) * (v - b[1]) <= b[2] * b[2];
      const std::array<int, 3> c = skin ? std::array<int, 3>{198, 134, 96} : std::array<int, 3>{50, 80, 150};
      // Some shading and texture so the skin test sees varied pixels.
      const int shade = ((u / 7 + v / 5) % 9) - 4;
      for (int k = 0; k < 3; ++k) img.at(u, v, k) = static_cast<std::uint8_t>(std::clamp(c[k] + shade, 0, 255));
    }
  return img;
}

void BM_CountFingers(benchmark::State& state) {
  const ColourImage img = hand_frame();
  if (count_fingers(img).fingers != 3) state.SkipWithError("the benchmark frame does not count 3");
  for (auto _ : state) benchmark::DoNotOptimize(count_fingers(img));
}
BENCHMARK(BM_CountFingers)->Unit(benchmark::kMillisecond);

// The paper's skin test alone (eq. 8 and 9 on every pixel of the full frame).
void BM_HsiSkinMask(benchmark::State& state) {
  const ColourImage img = hand_frame();
  for (auto _ : state) benchmark::DoNotOptimize(hsi_skin_mask(img));
}
BENCHMARK(BM_HsiSkinMask)->Unit(benchmark::kMillisecond);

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

// SURF against OpenCV's SIFT on the same grey frame (the card frame above, 640 x 480), detection and
// description, both on one thread: the speed goal (SURF >= 3x faster than SIFT; its
// repeatability half is asserted by SurfVsSift.TimingAndRepeatability in tests/perception/test_surf.cpp,
// which prints the same ratio on its 400 x 300 test image).
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "twinrig/perception/surf.hpp"

static Image<std::uint8_t> card_frame_grey() {
  const std::filesystem::path src = TWINRIG_SOURCE_DIR;
  return to_grey(read_colour_image(src / "tests/data/card_frame.png"));
}

static void BM_SurfDetectDescribe(benchmark::State& state) {
  const Image<std::uint8_t> grey = card_frame_grey();
  std::size_t n = 0;
  for (auto _ : state) {
    const SurfFeatures f = detect_and_describe_surf(grey);
    n = f.keypoints.size();
    benchmark::DoNotOptimize(f.descriptors.data());
  }
  state.counters["keypoints"] = static_cast<double>(n);
}
BENCHMARK(BM_SurfDetectDescribe)->Unit(benchmark::kMillisecond);

static void BM_SiftDetectDescribe(benchmark::State& state) {
  const Image<std::uint8_t> grey = card_frame_grey();
  const cv::Mat image(grey.height, grey.width, CV_8UC1, const_cast<std::uint8_t*>(grey.data.data()));
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::size_t n = 0;
  for (auto _ : state) {
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    sift->detectAndCompute(image, cv::noArray(), kps, desc);
    n = kps.size();
    benchmark::DoNotOptimize(desc.data);
  }
  cv::setNumThreads(threads);
  state.counters["keypoints"] = static_cast<double>(n);
}
BENCHMARK(BM_SiftDetectDescribe)->Unit(benchmark::kMillisecond);

// ---- Recording's image files (docs/benchmarks.md, "Recording"): a recorded frame's 0 / 255 mask of one
// object (an 80 x 60 blob in 640 x 480), through zlib and from its runs; a 640 x 480 rendered-like colour
// frame and noisy depth with the row filters the recorder uses.
#include "twinrig/perception/image_codec.hpp"
#include "twinrig/perception/image_io.hpp"
#include "twinrig/perception/mask_png.hpp"

namespace {

twinrig::perception::Image<std::uint8_t> blob_mask() {
  twinrig::perception::Image<std::uint8_t> m(640, 480);
  for (int v = 200; v < 260; ++v)
    for (int u = 300 + (v % 7); u < 380 - (v % 5); ++u) m.at(u, v) = 255;
  return m;
}

}  // namespace

static void BM_MaskPngThroughZlib(benchmark::State& state) {
  const auto mask = blob_mask();
  for (auto _ : state) benchmark::DoNotOptimize(twinrig::perception::grey_png(mask));
}
BENCHMARK(BM_MaskPngThroughZlib)->Unit(benchmark::kMicrosecond);

static void BM_MaskPngFromRuns(benchmark::State& state) {
  const auto spans = twinrig::perception::spans_of(blob_mask());
  for (auto _ : state) benchmark::DoNotOptimize(twinrig::perception::encode_mask_png(spans));
}
BENCHMARK(BM_MaskPngFromRuns)->Unit(benchmark::kMicrosecond);

static void BM_ColourPng(benchmark::State& state) {
  // Smooth shading with a little noise, as a rendered frame through the camera model.
  twinrig::perception::ColourImage c(640, 480, 3);
  std::uint32_t x = 1;
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      for (int k = 0; k < 3; ++k) x = x * 1664525u + 1013904223u, c.at(u, v, k) = static_cast<std::uint8_t>((u / 3 + v / 5 + 40 * k) % 200 + (x >> 29));
  const auto filter = static_cast<twinrig::perception::PngFilter>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(twinrig::perception::encode_png(c.data.data(), 640, 480, 3, 8, 0, filter));
}
BENCHMARK(BM_ColourPng)->ArgName("filter_adaptive0_none1_up2")->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
