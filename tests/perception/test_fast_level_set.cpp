#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "twinrig/perception/fast_level_set.hpp"
#include "twinrig/perception/log_polar.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace fast_level_set_test {

using namespace twinrig::perception;

namespace {

// Deterministic noise in [-1, 1) (own LCG, so the frames are the same on every standard library).
class Noise {
 public:
  explicit Noise(std::uint32_t seed) : state_(seed) {}
  double next() {
    state_ = state_ * 1664525u + 1013904223u;
    return (state_ >> 8) / double(1u << 24) * 2.0 - 1.0;
  }

 private:
  std::uint32_t state_;
};

// A bright disc (pixels with distance <= r from the centre) on a dark background, with uniform noise.
Image<float> disc_image(int w, int h, double cx, double cy, double r, double inside = 200.0,
                        double outside = 50.0, double noise = 15.0, std::uint32_t seed = 7) {
  Image<float> img(w, h, 1);
  Noise n(seed);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const bool in = std::hypot(u - cx, v - cy) <= r;
      img.at(u, v) = static_cast<float>((in ? inside : outside) + noise * n.next());
    }
  }
  return img;
}

// Axis-aligned square mask, half-size `half` around (cx, cy), clipped to the image.
Image<std::uint8_t> square_mask(int w, int h, int cx, int cy, int half) {
  Image<std::uint8_t> m(w, h, 1, 0);
  for (int v = std::max(0, cy - half); v <= std::min(h - 1, cy + half); ++v) {
    for (int u = std::max(0, cx - half); u <= std::min(w - 1, cx + half); ++u) m.at(u, v) = 255;
  }
  return m;
}

// 4-neighbours written independently of the implementation: rows wrap when asked, columns never.
std::vector<int> neighbours4(int idx, int w, int h, bool wrap) {
  const int u = idx % w, v = idx / w;
  std::vector<int> out;
  if (u > 0) out.push_back(idx - 1);
  if (u < w - 1) out.push_back(idx + 1);
  if (v > 0) out.push_back(idx - w);
  else if (wrap) out.push_back((h - 1) * w + u);
  if (v < h - 1) out.push_back(idx + w);
  else if (wrap) out.push_back(u);
  return out;
}

// Every list invariant of Shi & Karl / Hui et al. eq. 1-2, checked by a full pass.
::testing::AssertionResult list_invariants_hold(const FastLevelSet& ls) {
  const int w = ls.width(), h = ls.height();
  const bool wrap = ls.params().wrap_rows;
  const auto& phi = ls.phi().data;
  std::vector<int> membership(static_cast<std::size_t>(w) * h, 0);  // 1 = L_in, 2 = L_out
  for (const int idx : ls.l_in()) {
    if (membership[idx] != 0) return ::testing::AssertionFailure() << "L_in holds " << idx << " twice";
    membership[idx] = 1;
  }
  for (const int idx : ls.l_out()) {
    if (membership[idx] == 1) return ::testing::AssertionFailure() << idx << " is on both lists";
    if (membership[idx] == 2) return ::testing::AssertionFailure() << "L_out holds " << idx << " twice";
    membership[idx] = 2;
  }
  long inside = 0;
  double inside_sum = 0.0;
  for (int idx = 0; idx < w * h; ++idx) {
    const int p = phi[idx];
    const auto nb = neighbours4(idx, w, h, wrap);
    bool has_pos = false, has_neg = false;
    for (const int n : nb) {
      has_pos = has_pos || phi[n] > 0;
      has_neg = has_neg || phi[n] < 0;
    }
    if (p != -3 && p != -1 && p != 1 && p != 3) return ::testing::AssertionFailure() << "phi = " << p;
    if ((p == -1) != (membership[idx] == 1))
      return ::testing::AssertionFailure() << "phi " << p << " vs L_in membership at " << idx;
    if ((p == 1) != (membership[idx] == 2))
      return ::testing::AssertionFailure() << "phi " << p << " vs L_out membership at " << idx;
    if (p == -1 && !has_pos) return ::testing::AssertionFailure() << "L_in pixel " << idx << " has no phi > 0 neighbour";
    if (p == 1 && !has_neg) return ::testing::AssertionFailure() << "L_out pixel " << idx << " has no phi < 0 neighbour";
    if (p == -3 && has_pos) return ::testing::AssertionFailure() << "interior pixel " << idx << " touches phi > 0";
    if (p == 3 && has_neg) return ::testing::AssertionFailure() << "exterior pixel " << idx << " touches phi < 0";
    if (p < 0) {
      ++inside;
      inside_sum += ls.image().data[idx];
    }
  }
  if (inside != ls.inside_count())
    return ::testing::AssertionFailure() << "inside count " << ls.inside_count() << " vs " << inside;
  if (inside > 0 && std::abs(inside_sum / inside - ls.inside_mean()) > 1e-6)
    return ::testing::AssertionFailure() << "running c1 " << ls.inside_mean() << " vs " << inside_sum / inside;
  return ::testing::AssertionSuccess();
}

struct DiscFit {
  double area_radius = 0;      // sqrt(area / pi)
  double crossing_radius = 0;  // mean distance of the zero crossings from the true centre
  double max_crossing_error = 0;
  double cx = 0, cy = 0;       // region centroid
};

DiscFit fit_disc(const FastLevelSet& ls, double cx, double cy, double r) {
  DiscFit f;
  long n = 0;
  for (int v = 0; v < ls.height(); ++v) {
    for (int u = 0; u < ls.width(); ++u) {
      if (ls.phi().at(u, v) < 0) {
        ++n;
        f.cx += u;
        f.cy += v;
      }
    }
  }
  f.area_radius = std::sqrt(n / std::numbers::pi);
  if (n > 0) {
    f.cx /= n;
    f.cy /= n;
  }
  const auto crossings = ls.zero_crossings();
  for (const auto& p : crossings) {
    const double d = std::hypot(p.x() - cx, p.y() - cy);
    f.crossing_radius += d;
    f.max_crossing_error = std::max(f.max_crossing_error, std::abs(d - r));
  }
  if (!crossings.empty()) f.crossing_radius /= crossings.size();
  return f;
}

constexpr int kW = 96, kH = 88;
constexpr double kCx = 47.3, kCy = 42.6, kR = 20.0;

}  // namespace

TEST(FastLevelSet, BrightDiscFromSmallerSquareConverges) {
  const Image<float> img = disc_image(kW, kH, kCx, kCy, kR);
  FastLevelSet ls;
  const LevelSetRunStats s = ls.segment(img, square_mask(kW, kH, 47, 43, 8));
  const DiscFit f = fit_disc(ls, kCx, kCy, kR);
  std::printf("[ figures  ] disc from smaller square: %d data + %d smoothing iterations, %d outer cycles, "
              "area radius %.3f, crossing radius %.3f (true %.1f), max crossing error %.3f\n",
              s.data_iterations, s.smoothing_iterations, s.outer_cycles, f.area_radius, f.crossing_radius,
              kR, f.max_crossing_error);
  EXPECT_TRUE(s.converged);
  EXPECT_NEAR(f.area_radius, kR, 1.0);
  EXPECT_NEAR(f.crossing_radius, kR, 1.0);
  EXPECT_LT(f.max_crossing_error, 1.5);
  EXPECT_NEAR(f.cx, kCx, 0.5);
  EXPECT_NEAR(f.cy, kCy, 0.5);
  EXPECT_TRUE(list_invariants_hold(ls));
}

TEST(FastLevelSet, BrightDiscFromLargerSquareConverges) {
  const Image<float> img = disc_image(kW, kH, kCx, kCy, kR);
  FastLevelSet ls;
  const LevelSetRunStats s = ls.segment(img, square_mask(kW, kH, 45, 40, 32));
  const DiscFit f = fit_disc(ls, kCx, kCy, kR);
  std::printf("[ figures  ] disc from larger square: %d data + %d smoothing iterations, %d outer cycles, "
              "area radius %.3f, crossing radius %.3f (true %.1f), max crossing error %.3f\n",
              s.data_iterations, s.smoothing_iterations, s.outer_cycles, f.area_radius, f.crossing_radius,
              kR, f.max_crossing_error);
  EXPECT_TRUE(s.converged);
  EXPECT_NEAR(f.area_radius, kR, 1.0);
  EXPECT_NEAR(f.crossing_radius, kR, 1.0);
  EXPECT_LT(f.max_crossing_error, 1.5);
  EXPECT_TRUE(list_invariants_hold(ls));
}

TEST(FastLevelSet, ListInvariantsHoldAfterEveryIteration) {
  for (const bool wrap : {false, true}) {
    const Image<float> img = disc_image(kW, kH, kCx, kCy, kR, 200, 50, 40.0, 11);  // noisy on purpose
    FastLevelSetParams p;
    p.wrap_rows = wrap;
    FastLevelSet ls(p);
    int calls = 0, data_calls = 0, smoothing_calls = 0;
    ls.set_iteration_callback([&](const FastLevelSet& l, LevelSetCycle cycle, int) {
      ++calls;
      (cycle == LevelSetCycle::kData ? data_calls : smoothing_calls)++;
      EXPECT_TRUE(list_invariants_hold(l)) << "wrap " << wrap << ", after iteration " << calls;
    });
    // Initial region: an L-shape touching the top and bottom rows, so the wrap is exercised.
    Image<std::uint8_t> mask = square_mask(kW, kH, 30, 40, 10);
    for (int v = 0; v < kH; ++v) mask.at(60, v) = 255;
    ls.initialise(img, mask);
    EXPECT_TRUE(list_invariants_hold(ls)) << "after initialise";
    const LevelSetRunStats s = ls.evolve();
    EXPECT_EQ(calls, s.data_iterations + s.smoothing_iterations);
    EXPECT_EQ(data_calls, s.data_iterations);
    EXPECT_EQ(smoothing_calls, s.smoothing_iterations);
    EXPECT_GT(data_calls, 5);
    EXPECT_GT(smoothing_calls, 0);

    // The step API gives the same guarantees.
    ls.set_iteration_callback({});
    ls.initialise(img, mask);
    for (int i = 0; i < 12; ++i) {
      ls.data_iteration();
      ASSERT_TRUE(list_invariants_hold(ls)) << "step data " << i;
      if (i % 4 == 3) {
        ls.smoothing_iteration();
        ASSERT_TRUE(list_invariants_hold(ls)) << "step smoothing " << i;
      }
    }
  }
}

TEST(FastLevelSet, ChanVeseEnergyDoesNotIncreaseInCycleOne) {
  // Two starts (growing and shrinking) on a noisy, low-contrast disc; k = 1.
  const Image<float> img = disc_image(kW, kH, kCx, kCy, kR, 120, 80, 30.0, 3);
  for (const int half : {6, 34}) {
    FastLevelSetParams p;
    p.k = 1.0;
    p.lambda1 = 0.7;
    FastLevelSet ls(p);
    ls.initialise(img, square_mask(kW, kH, 44, 45, half));
    double previous = ls.chan_vese_energy();
    const double start = previous;
    int data_iterations = 0;
    ls.set_iteration_callback([&](const FastLevelSet& l, LevelSetCycle cycle, int) {
      const double e = l.chan_vese_energy();
      if (cycle == LevelSetCycle::kData) {
        ++data_iterations;
        EXPECT_LE(e, previous * (1.0 + 1e-12)) << "start half " << half << ", data iteration " << data_iterations;
      }
      previous = e;  // smoothing may raise the data energy; cycle one then starts from there
    });
    ls.evolve();
    EXPECT_GT(data_iterations, 3);
    EXPECT_LT(ls.chan_vese_energy(), 0.9 * start);
  }
}

TEST(FastLevelSet, TrackingRefindsADiscMovedByThreePixels) {
  const Image<float> frame0 = disc_image(kW, kH, kCx, kCy, kR, 200, 50, 15.0, 5);
  const Image<float> frame1 = disc_image(kW, kH, kCx + 3.0, kCy, kR, 200, 50, 15.0, 6);
  const Image<float> frame2 = disc_image(kW, kH, kCx + 3.0, kCy - 3.0, kR, 200, 50, 15.0, 8);
  FastLevelSet ls;
  ls.segment(frame0, square_mask(kW, kH, 47, 43, 8));
  const LevelSetRunStats s1 = ls.track(frame1);
  DiscFit f = fit_disc(ls, kCx + 3.0, kCy, kR);
  std::printf("[ figures  ] track +3 px in x: %d data + %d smoothing iterations, centroid (%.2f, %.2f) "
              "true (%.2f, %.2f), area radius %.3f\n",
              s1.data_iterations, s1.smoothing_iterations, f.cx, f.cy, kCx + 3.0, kCy, f.area_radius);
  EXPECT_TRUE(s1.converged);
  EXPECT_NEAR(f.cx, kCx + 3.0, 1.0);
  EXPECT_NEAR(f.cy, kCy, 1.0);
  EXPECT_NEAR(f.area_radius, kR, 1.0);
  EXPECT_NEAR(f.crossing_radius, kR, 1.0);

  const LevelSetRunStats s2 = ls.track(frame2);
  f = fit_disc(ls, kCx + 3.0, kCy - 3.0, kR);
  EXPECT_TRUE(s2.converged);
  EXPECT_NEAR(f.cx, kCx + 3.0, 1.0);
  EXPECT_NEAR(f.cy, kCy - 3.0, 1.0);
  EXPECT_NEAR(f.crossing_radius, kR, 1.0);
  EXPECT_TRUE(list_invariants_hold(ls));
}

TEST(FastLevelSet, StopConditionHoldsOnTheTrueDiscAndFailsOffIt) {
  const Image<float> img = disc_image(kW, kH, kCx, kCy, kR, 200, 50, 0.0);
  Image<std::uint8_t> truth(kW, kH, 1, 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) truth.at(u, v) = std::hypot(u - kCx, v - kCy) <= kR ? 255 : 0;
  FastLevelSet ls;
  ls.initialise(img, truth);
  EXPECT_TRUE(ls.stop_condition_holds());
  // F > 0 means "object-like": positive on a disc pixel, negative on a background pixel.
  EXPECT_GT(ls.speed(47, 43), 0.0);
  EXPECT_LT(ls.speed(2, 2), 0.0);
  EXPECT_EQ(ls.data_iteration(), 0);
  ls.initialise(img, square_mask(kW, kH, 47, 43, 5));
  EXPECT_FALSE(ls.stop_condition_holds());
}

TEST(FastLevelSet, LogPolarDiscWithWrapMapsBackToTheRightRadius) {
  // A red disc on a grey-green background in a 200 x 187 window, fixation point 3 px off its centre.
  const int w = 200, h = 187;
  const double cx = 101.4, cy = 92.7, r = 30.0;
  ColourImage rgb(w, h, 3);
  Noise n(21);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const bool in = std::hypot(u - cx, v - cy) <= r;
      const int jitter = static_cast<int>(6 * n.next());
      rgb.at(u, v, 0) = static_cast<std::uint8_t>((in ? 200 : 110) + jitter);
      rgb.at(u, v, 1) = static_cast<std::uint8_t>((in ? 40 : 120) + jitter);
      rgb.at(u, v, 2) = static_cast<std::uint8_t>((in ? 50 : 100) + jitter);
    }
  }
  const ChromaSelection chroma = select_chroma_channel(rgb);
  EXPECT_EQ(chroma.chosen, ChromaChannel::kV);

  const LogPolarMap map({99.0, 95.0}, kHuiLogPolarRings, kHuiLogPolarAngles, 93.0);
  const Image<float> lp = resample_to_log_polar(chroma.channel, map);
  // Initial region: a 21 x 21 square around the fixation point, mapped into log-polar.
  Image<std::uint8_t> cart_mask(w, h, 1, 0);
  for (int v = 85; v <= 105; ++v)
    for (int u = 89; u <= 109; ++u) cart_mask.at(u, v) = 255;
  const Image<std::uint8_t> lp_mask = resample_mask_to_log_polar(cart_mask, map);

  FastLevelSetParams p;
  p.wrap_rows = true;
  FastLevelSet ls(p);
  ls.set_iteration_callback([](const FastLevelSet& l, LevelSetCycle, int) { EXPECT_TRUE(list_invariants_hold(l)); });
  const LevelSetRunStats s = ls.segment(lp, lp_mask);
  EXPECT_TRUE(s.converged);

  // In log-polar the boundary is an open line crossing every theta row.
  for (int t = 0; t < map.angles(); ++t) {
    EXPECT_LT(ls.phi().at(0, t), 0) << "row " << t;
    EXPECT_GT(ls.phi().at(map.rings() - 1, t), 0) << "row " << t;
  }

  // Sub-pixel zero crossings mapped back: at the true radius from the true centre.
  const auto crossings = ls.zero_crossings();
  const auto contour = log_polar_points_to_image(std::span<const Eigen::Vector2d>(crossings), map);
  ASSERT_GE(contour.size(), static_cast<std::size_t>(map.angles()));
  double mean = 0, worst = 0;
  for (const auto& q : contour) {
    const double d = std::hypot(q.x() - cx, q.y() - cy);
    mean += d;
    worst = std::max(worst, std::abs(d - r));
  }
  mean /= contour.size();

  // L_in pixels mapped back: the inner boundary, inside the disc by at most one ring step.
  const auto l_in = ls.l_in_points();
  const auto inner = log_polar_points_to_image(std::span<const Eigen::Vector2i>(l_in), map);
  double inner_mean = 0, inner_worst_outside = -1e9, inner_worst_inside = 0;
  for (const auto& q : inner) {
    const double d = std::hypot(q.x() - cx, q.y() - cy);
    inner_mean += d;
    inner_worst_outside = std::max(inner_worst_outside, d - r);
    inner_worst_inside = std::max(inner_worst_inside, r - d);
  }
  inner_mean /= inner.size();
  const double ring_step = map.radius_of_rho(map.rho_of_radius(r) + 1.0) - r;  // px per rho column at r
  std::printf("[ figures  ] log-polar disc: %d data + %d smoothing iterations; zero crossings mean radius "
              "%.3f (true %.1f), worst %.3f px; L_in mean radius %.3f, ring step at r %.3f px; chosen %s "
              "(std U %.2f, V %.2f)\n",
              s.data_iterations, s.smoothing_iterations, mean, r, worst, inner_mean, ring_step,
              chroma.chosen == ChromaChannel::kV ? "V" : "U", chroma.std_u, chroma.std_v);
  EXPECT_NEAR(mean, r, 1.0);
  EXPECT_LT(worst, 1.5);
  EXPECT_NEAR(inner_mean, r - 0.5 * ring_step, 1.0);
  EXPECT_LT(inner_worst_outside, 0.5);
  EXPECT_LT(inner_worst_inside, ring_step + 1.0);
}

TEST(FastLevelSet, TrackingUpdatesConvergeOnAPaperSizedLogPolarImage) {
  // Hui et al.'s log-polar size: 93 rings x 167 angles. A disc of radius 30 px moving 2 px per frame
  // past the fixation point; every update converges (the time per update is BM_LevelSetTracking's).
  const LogPolarMap map({100.0, 93.0}, kHuiLogPolarRings, kHuiLogPolarAngles, 93.0);
  constexpr int kFrames = 20;
  std::vector<Image<float>> frames;
  for (int i = 0; i <= kFrames; ++i) {
    const int step = i % 8 < 4 ? i % 8 : 8 - i % 8;  // 0 1 2 3 4 3 2 1 0 ...: 2 px per frame
    frames.push_back(
        resample_to_log_polar(disc_image(200, 187, 96.0 + 2.0 * step, 93.0, 30.0, 200, 50, 10.0, 30 + i), map));
  }
  Image<std::uint8_t> init(map.rings(), map.angles(), 1, 0);
  for (int t = 0; t < map.angles(); ++t)
    for (int c = 0; c < static_cast<int>(map.rho_of_radius(10.0)); ++c) init.at(c, t) = 255;
  FastLevelSetParams p;
  p.wrap_rows = true;
  FastLevelSet ls(p);
  ls.segment(frames[0], init);
  for (int i = 1; i <= kFrames; ++i) {
    const LevelSetRunStats s = ls.track(frames[i]);
    EXPECT_TRUE(s.converged) << "frame " << i;
  }
  EXPECT_FALSE(ls.l_in().empty());
}

TEST(FastLevelSet, BadInputThrows) {
  FastLevelSetParams bad;
  bad.gaussian_size = 4;
  EXPECT_THROW(FastLevelSet{bad}, std::invalid_argument);
  bad = {};
  bad.gaussian_sigma = 0.0;
  EXPECT_THROW(FastLevelSet{bad}, std::invalid_argument);
  bad = {};
  bad.max_outer_cycles = 0;
  EXPECT_THROW(FastLevelSet{bad}, std::invalid_argument);

  FastLevelSet ls;
  EXPECT_THROW(ls.track(Image<float>(10, 10)), std::logic_error);
  EXPECT_THROW(ls.initialise(Image<float>(10, 10), Image<std::uint8_t>(10, 9)), std::invalid_argument);
  EXPECT_THROW(ls.initialise(Image<float>(10, 10, 3), Image<std::uint8_t>(10, 10)), std::invalid_argument);
  ls.initialise(Image<float>(10, 10), Image<std::uint8_t>(10, 10));
  EXPECT_THROW(ls.track(Image<float>(11, 10)), std::invalid_argument);
}

}  // namespace fast_level_set_test
