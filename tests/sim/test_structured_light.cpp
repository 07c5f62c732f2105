#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "twinrig/apps/validation.hpp"

namespace fs = std::filesystem;

#include <cmath>

#include "twinrig/perception/raw_depth.hpp"
#include "twinrig/sim/structured_light.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace structured_light_test {

using namespace twinrig;
using perception::DepthImage;

namespace {

perception::CameraIntrinsics k_xtion() {
  auto k = perception::xtion_table1_intrinsics();
  k.k1 = k.k2 = 0;
  return k;
}

sim::StructuredLightConfig all_off() {
  sim::StructuredLightConfig c;
  c.quantise_disparity = c.axial_noise = c.lateral_noise = c.grazing_holes = c.shadows = c.range_limits = false;
  return c;
}

// Depth image of the plane n . X = d in the camera frame.
DepthImage plane(const perception::CameraIntrinsics& k, double nx, double ny, double nz, double d) {
  DepthImage img(k.width, k.height);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const double denom = nx * (u - k.cx) / k.fx + ny * (v - k.cy) / k.fy + nz;
      img.at(u, v) = denom > 1e-9 ? static_cast<float>(d / denom) : 0.0f;
    }
  return img;
}

}  // namespace

TEST(StructuredLight, AllEffectsOffIsIdentity) {
  const auto k = k_xtion();
  const DepthImage ideal = plane(k, 0.1, 0.2, 1.0, 1.3);
  DepthImage out;
  sim::apply_structured_light(all_off(), k, ideal, 3, 0, out);
  EXPECT_EQ(out, ideal);
}

// Noise mean and standard deviation within 10 % of Nguyen's model, over many pixels, at several depths.
TEST(StructuredLight, AxialNoiseMatchesTheModel) {
  const auto k = k_xtion();
  auto cfg = all_off();
  cfg.axial_noise = true;
  for (double z0 : {0.6, 1.0, 2.0, 3.5}) {
    const DepthImage ideal = plane(k, 0, 0, 1, z0);
    DepthImage out;
    double sum = 0, sum2 = 0, model2 = 0;
    long long n = 0;
    for (int frame = 0; frame < 2; ++frame) {
      sim::apply_structured_light(cfg, k, ideal, 11, frame, out);
      for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
          const double e = out.at(u, v) - z0;
          const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1);
          const double theta = std::acos(1.0 / ray.norm());
          const double s = sim::axial_noise_sigma(z0, theta);
          sum += e, sum2 += e * e, model2 += s * s, ++n;
        }
    }
    const double mean = sum / n, std = std::sqrt(sum2 / n - mean * mean), model = std::sqrt(model2 / n);
    EXPECT_LT(std::abs(mean), 0.1 * model) << "z = " << z0;
    EXPECT_NEAR(std / model, 1.0, 0.10) << "z = " << z0;
    EXPECT_NEAR(sim::axial_noise_sigma(z0, 0.0), 0.0012 + 0.0019 * (z0 - 0.4) * (z0 - 0.4), 1e-12);
  }
}

TEST(StructuredLight, DisparityIsQuantisedToAnEighthPixel) {
  const auto k = k_xtion();
  auto cfg = all_off();
  cfg.quantise_disparity = true;
  const DepthImage ideal = plane(k, 0.6, 0, 1, 1.0);  // a ramp of depths from ~0.7 to ~1.6 m
  DepthImage out;
  sim::apply_structured_light(cfg, k, ideal, 1, 0, out);
  const double fb = k.fx * cfg.baseline_m;
  double sum2 = 0, model2 = 0;
  long long n = 0;
  for (std::size_t i = 0; i < out.data.size(); ++i) {
    if (ideal.data[i] <= 0) continue;
    const double steps = fb / out.data[i] / 0.125;
    ASSERT_NEAR(steps, std::round(steps), 1e-3);
    const double e = out.data[i] - ideal.data[i];
    const double q = ideal.data[i] * ideal.data[i] / fb * 0.125;
    sum2 += e * e, model2 += q * q / 12, ++n;
  }
  EXPECT_NEAR(std::sqrt(sum2 / n) / std::sqrt(model2 / n), 1.0, 0.10);
}

// With raw codes out, the code is the device's disparity: each pixel gets the code nearest its noisy depth,
// the depth out is that code's, and no code is skipped (quantising to disparity steps first, which are
// coarser than the codes beyond about 2.5 m with the Kinect's 591 px infrared focal length, skipped codes).
TEST(StructuredLight, RawCodesAreTheOnlyQuantisation) {
  const auto k = k_xtion();
  auto cfg = all_off();
  cfg.quantise_disparity = cfg.axial_noise = true;
  cfg.ir_focal_px = 591;
  const DepthImage ideal = plane(k, 0.6, 0, 1, 2.6);  // a ramp of depths from ~1.9 to ~4.1 m
  DepthImage ideal_noisy, out;
  perception::RawDepthImage raw;
  auto no_quantisation = cfg;
  no_quantisation.quantise_disparity = false;
  sim::apply_structured_light(no_quantisation, k, ideal, 4, 0, ideal_noisy);
  sim::apply_structured_light(cfg, k, ideal, 4, 0, out, &raw);
  std::vector<int> seen(perception::kRawNoReading, 0);
  int lo = perception::kRawNoReading, hi = 0;
  for (std::size_t i = 0; i < out.data.size(); ++i) {
    if (ideal.data[i] <= 0) continue;
    const std::uint16_t code = raw.data[i];
    const double z = ideal_noisy.data[i];  // the same draws without the quantisation
    const double step = std::max(perception::raw_code_to_metres(code + 1) - perception::raw_code_to_metres(code),
                                 perception::raw_code_to_metres(code) - perception::raw_code_to_metres(code - 1));
    ASSERT_LE(std::abs(perception::raw_code_to_metres(code) - z), 0.5 * step + 1e-6) << i;  // the nearest code
    ASSERT_NEAR(out.data[i], perception::raw_code_to_metres(code), 1e-5) << i;
    ++seen[code], lo = std::min<int>(lo, code), hi = std::max<int>(hi, code);
  }
  ASSERT_GT(hi - lo, 50);
  for (int c = lo; c <= hi; ++c) EXPECT_GT(seen[c], 0) << "code " << c << " (" << perception::raw_code_to_metres(c) << " m) skipped";
}

// Flickering holes: the share of pixels that ever lose a reading is flicker_fraction + flicker_quadratic z^2,
// the same pixels in every frame, and each of them loses flicker_dropout of its frames.
TEST(StructuredLight, FlickeringHolesAreAFixedShareOfPixelsDroppingAtTheirRate) {
  const auto k = k_xtion();
  auto cfg = all_off();
  cfg.flicker_fraction = 0.06, cfg.flicker_quadratic_per_m2 = 0.01, cfg.flicker_dropout = 0.4;
  const double z = 2.0, want_share = 0.06 + 0.01 * z * z;
  const DepthImage ideal = plane(k, 0, 0, 1, z);
  constexpr int kFrames = 40;
  std::vector<int> lost(ideal.data.size(), 0), lost_first_half(ideal.data.size(), 0);
  DepthImage out;
  for (int f = 0; f < kFrames; ++f) {
    sim::apply_structured_light(cfg, k, ideal, 9, f, out);
    for (std::size_t i = 0; i < out.data.size(); ++i) {
      if (out.data[i] > 0) {
        ASSERT_FLOAT_EQ(out.data[i], ideal.data[i]);
        continue;
      }
      ++lost[i];
      if (f < kFrames / 2) ++lost_first_half[i];
    }
  }
  long long flickering = 0, frames_lost = 0, only_second_half = 0;
  for (std::size_t i = 0; i < lost.size(); ++i) {
    if (!lost[i]) continue;
    ++flickering, frames_lost += lost[i];
    only_second_half += lost_first_half[i] == 0;
  }
  const double n = static_cast<double>(lost.size());
  const double ever = 1.0 - std::pow(1.0 - 0.4, kFrames);  // a flickering pixel misses some frame
  EXPECT_NEAR(flickering / n, want_share * ever, 0.005);
  EXPECT_NEAR(static_cast<double>(frames_lost) / (flickering * kFrames), 0.4 / ever, 0.01);
  // Fixed in time: a pixel that flickers in the second half flickered in the first (but for the 0.6^20 chance).
  EXPECT_LT(static_cast<double>(only_second_half) / flickering, 0.001);
  auto off = cfg;
  off.flicker_dropout = 0.0;
  sim::apply_structured_light(off, k, ideal, 9, 0, out);
  EXPECT_EQ(std::count(out.data.begin(), out.data.end(), 0.0f), 0);
}

TEST(StructuredLight, LateralNoiseDisplacesSamples) {
  const auto k = k_xtion();
  auto cfg = all_off();
  cfg.lateral_noise = true;
  const double slope = 0.0005;  // m per pixel along u
  DepthImage ideal(k.width, k.height);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) ideal.at(u, v) = static_cast<float>(1.0 + slope * u);
  DepthImage out;
  sim::apply_structured_light(cfg, k, ideal, 5, 0, out);
  double sum2 = 0;
  long long n = 0;
  for (int v = 10; v < k.height - 10; ++v)
    for (int u = 10; u < k.width - 10; ++u) {
      const double e = (out.at(u, v) - ideal.at(u, v)) / slope;  // displacement in pixels along u
      sum2 += e * e, ++n;
    }
  // A rounded N(0, sigma) displacement has variance sigma^2 + 1/12 (Sheppard); the ramp's incidence
  // is about 16 degrees.
  const double sigma = sim::lateral_noise_sigma_px(std::atan(slope * k.fx));
  EXPECT_NEAR(std::sqrt(sum2 / n), std::sqrt(sigma * sigma + 1.0 / 12), 0.1 * sigma);
}

TEST(StructuredLight, ProjectorShadowBesideAnOccluder) {
  const auto k = k_xtion();
  auto cfg = all_off();
  cfg.shadows = true;
  const double z_near = 0.8, z_far = 1.0;
  DepthImage ideal(k.width, k.height, 1, static_cast<float>(z_far));
  for (int v = 0; v < k.height; ++v)
    for (int u = 300; u <= 340; ++u) ideal.at(u, v) = static_cast<float>(z_near);
  DepthImage out;
  sim::apply_structured_light(cfg, k, ideal, 1, 0, out);
  // Projector at +x: the shadow lies left of the occluder, fx b (1/z1 - 1/z2) pixels wide.
  const double width = k.fx * cfg.baseline_m * (1 / z_near - 1 / z_far);
  const int v = 240;
  for (int u = 300; u <= 340; ++u) EXPECT_GT(out.at(u, v), 0) << u;
  for (int u = 0; u < 300; ++u) {
    const bool in_shadow = u >= 300 - width + 0.5;
    EXPECT_EQ(out.at(u, v) == 0, in_shadow) << "u = " << u << ", shadow width " << width;
  }
  for (int u = 341; u < k.width; ++u) EXPECT_GT(out.at(u, v), 0) << u;
  // With the projector on the other side the shadow moves to the right.
  cfg.baseline_m = -0.075;
  sim::apply_structured_light(cfg, k, ideal, 1, 0, out);
  EXPECT_GT(out.at(295, v), 0);
  EXPECT_EQ(out.at(345, v), 0);
}

TEST(StructuredLight, GrazingIncidenceAndRangeGiveNoDepth) {
  const auto k = k_xtion();
  auto cfg = all_off();
  cfg.grazing_holes = true;
  DepthImage out;
  // Plane normal at 86 degrees to the optical axis: incidence > 82 degrees near the centre.
  const double a = 86.0 * M_PI / 180.0;
  sim::apply_structured_light(cfg, k, plane(k, std::sin(a), 0, std::cos(a), 0.1), 1, 0, out);
  EXPECT_EQ(out.at(320, 240), 0.0f);
  const double b = 45.0 * M_PI / 180.0;
  const DepthImage ok = plane(k, std::sin(b), 0, std::cos(b), 1.0);
  sim::apply_structured_light(cfg, k, ok, 1, 0, out);
  EXPECT_GT(out.at(320, 240), 0.0f);

  cfg = all_off();
  cfg.range_limits = true;
  sim::apply_structured_light(cfg, k, plane(k, 0, 0, 1, 0.3), 1, 0, out);
  EXPECT_EQ(out.at(320, 240), 0.0f);
  sim::apply_structured_light(cfg, k, plane(k, 0, 0, 1, 4.5), 1, 0, out);
  EXPECT_EQ(out.at(320, 240), 0.0f);
  sim::apply_structured_light(cfg, k, plane(k, 0, 0, 1, 2.0), 1, 0, out);
  EXPECT_FLOAT_EQ(out.at(320, 240), 2.0f);
}

TEST(StructuredLight, DeterministicFromSeedAndFrame) {
  const auto k = k_xtion();
  const DepthImage ideal = plane(k, 0.2, 0.1, 1, 1.2);
  DepthImage a, b, c, d;
  sim::apply_structured_light({}, k, ideal, 42, 7, a);
  sim::apply_structured_light({}, k, ideal, 42, 7, b);
  sim::apply_structured_light({}, k, ideal, 43, 7, c);
  sim::apply_structured_light({}, k, ideal, 42, 8, d);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(a, d);
}

// The simulator emits the inverse of eq. 14; perception's eq. 14 gets the depth back within one
// quantisation step (the depth difference of neighbouring codes).
TEST(RawCode, RoundTripThroughEq14WithinOneStep) {
  for (double z = 0.5; z <= 4.0; z += 0.0005) {
    const std::uint16_t code = sim::metres_to_raw_code(z);
    ASSERT_NE(code, perception::kRawNoReading) << z;
    const double back = perception::raw_code_to_metres(code);
    const double step = std::max(perception::raw_code_to_metres(code + 1) - back,
                                 back - perception::raw_code_to_metres(code - 1));
    EXPECT_LE(std::abs(back - z), 0.5 * step + 1e-12) << "z = " << z;  // nearest code: half a step
  }
  EXPECT_EQ(sim::metres_to_raw_code(0.0), perception::kRawNoReading);
  EXPECT_EQ(sim::metres_to_raw_code(1e3), perception::kRawNoReading);
  EXPECT_LT(sim::raw_code_min_depth(), 0.5);
  EXPECT_GT(sim::raw_code_max_depth(), 4.0);
}

TEST(CounterRandom, NormalDrawsHaveUnitVariance) {
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = sim::counter_normal(9, i, 0, i % 4);
    sum += x, sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
}

// The twin's depth steps against a real Kinect v1 (TUM freiburg1 frames of shared/real/): the disparity
// is measured in the infrared camera (591 px), not in the 525 px colour camera the depth is registered to.
TEST(StructuredLight, DepthStepsMatchTheRealKinectFrom1To4Point5Metres) {
  const fs::path real = fs::path(TWINRIG_SOURCE_DIR) / ".." / "shared" / "real" / "kinect_tum_fr1";
  if (!fs::exists(real / "depth.txt")) GTEST_SKIP() << real << " is absent: twin depth steps not compared with a real Kinect";
  const apps::DepthStepReport measured = apps::measure_depth_steps(real, 591, 0.075);

  // A floor seen at a slant: 1/z linear in the row, 0.8 m at the bottom to 5 m at the top; stored as the
  // TUM layout stores depth (1/5000 m).
  perception::CameraIntrinsics k;
  k.width = 640, k.height = 480, k.fx = k.fy = 525.0, k.cx = 319.5, k.cy = 239.5;
  sim::StructuredLightConfig cfg;
  cfg.ir_focal_px = 591.0;
  cfg.range_limits = false;
  std::vector<perception::DepthImage> frames;
  for (int frame = 0; frame < 4; ++frame) {
    perception::DepthImage ideal(k.width, k.height, 1, 0.0f), out;
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) {
        const double t = static_cast<double>(v * k.width + u) / (k.width * k.height);
        ideal.at(u, v) = static_cast<float>(1.0 / (1.0 / 5.0 + t * (1.0 / 0.8 - 1.0 / 5.0)));
      }
    out = ideal;
    sim::apply_structured_light(cfg, k, ideal, 7, frame, out);
    for (float& z : out.data) z = std::round(z * 5000.0f) / 5000.0f;
    frames.push_back(std::move(out));
  }
  apps::DepthStepReport twin = apps::measure_depth_steps(frames, 591, 0.075);
  twin.source = "the structured-light model on a slanted floor";
  std::cout << apps::format_depth_report(measured, &twin);
  int compared = 0;
  for (const auto& r : measured.bins) {
    if (r.z_min < 1.0 - 1e-9 || r.z_max > 4.5 + 1e-9) continue;
    const auto t = std::find_if(twin.bins.begin(), twin.bins.end(), [&](const apps::DepthStepBin& b) { return std::abs(b.z_min - r.z_min) < 1e-9; });
    ASSERT_NE(t, twin.bins.end()) << r.z_min;
    EXPECT_NEAR(t->median_gap_m / r.median_gap_m, 1.0, 0.10) << r.z_min << "-" << r.z_max << " m";
    ++compared;
  }
  EXPECT_GE(compared, 6);
}

}  // namespace structured_light_test
