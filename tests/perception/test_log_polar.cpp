#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "twinrig/perception/log_polar.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace log_polar_test {

using namespace twinrig::perception;

namespace {

constexpr double kPi = std::numbers::pi;

// A smooth pattern in polar form around (cx, cy), rotated by `alpha` (image frame, +x towards +y):
// value(p) = pattern(R(-alpha) (p - c)). Vanishes smoothly at the centre.
double pattern(double x, double y, double cx, double cy, double alpha) {
  const double dx = x - cx, dy = y - cy;
  const double r = std::hypot(dx, dy);
  const double a = std::atan2(dy, dx) - alpha;
  const double envelope = r * r / (r * r + 400.0);
  return 100.0 + envelope * (40.0 * std::cos(3.0 * a + 0.4) + 25.0 * std::sin(a)) + 0.3 * r;
}

Image<float> pattern_image(int w, int h, double cx, double cy, double alpha) {
  Image<float> img(w, h, 1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) img.at(u, v) = static_cast<float>(pattern(u, v, cx, cy, alpha));
  return img;
}

double periodic_distance(double a, double b, double period) {
  const double d = std::fmod(std::abs(a - b), period);
  return std::min(d, period - d);
}

}  // namespace

TEST(LogPolar, CoordinateRoundTripIsExact) {
  const LogPolarMap map({98.3, 91.7}, kHuiLogPolarRings, kHuiLogPolarAngles, 93.0);
  double worst_xy = 0, worst_lp = 0;
  // Cartesian -> log-polar -> Cartesian over a dense grid (including the centre and far points).
  for (double y = -150.0; y <= 350.0; y += 1.37) {
    for (double x = -150.0; x <= 350.0; x += 1.91) {
      const Eigen::Vector2d xy(x, y);
      const Eigen::Vector2d lp = map.to_log_polar(xy);
      EXPECT_GE(lp.x(), 0.0);
      EXPECT_GE(lp.y(), 0.0);
      EXPECT_LT(lp.y(), map.angles());
      worst_xy = std::max(worst_xy, (map.from_log_polar(lp) - xy).norm());
    }
  }
  // Log-polar -> Cartesian -> log-polar (theta compared modulo T; rho > 0 so theta is defined).
  for (double rho = 0.05; rho <= map.rings(); rho += 0.173) {
    for (double theta = 0.0; theta < map.angles(); theta += 0.291) {
      const Eigen::Vector2d back = map.to_log_polar(map.from_log_polar(rho, theta));
      worst_lp = std::max(worst_lp, std::abs(back.x() - rho));
      worst_lp = std::max(worst_lp, periodic_distance(back.y(), theta, map.angles()));
    }
  }
  EXPECT_LT(worst_xy, 1e-9);
  EXPECT_LT(worst_lp, 1e-9);
  EXPECT_EQ(map.to_log_polar(map.centre()), Eigen::Vector2d(0.0, 0.0));
}

TEST(LogPolar, RadiusEndpointsAndDefinition) {
  const LogPolarMap map({0.0, 0.0}, 93, 167, 93.0);
  EXPECT_DOUBLE_EQ(map.rho_of_radius(0.0), 0.0);
  EXPECT_NEAR(map.rho_of_radius(93.0), 93.0, 1e-12);
  EXPECT_NEAR(map.scale(), 93.0 / std::log(94.0), 1e-12);
  // rho = M ln(r + 1); theta = T angle / 2 pi, angle from +x towards +y.
  const Eigen::Vector2d lp = map.to_log_polar({0.0, 10.0});
  EXPECT_NEAR(lp.x(), map.scale() * std::log(11.0), 1e-12);
  EXPECT_NEAR(lp.y(), 167.0 / 4.0, 1e-12);
  EXPECT_NEAR(map.to_log_polar({0.0, -10.0}).y(), 167.0 * 3.0 / 4.0, 1e-12);
}

TEST(LogPolar, RotationByNinetyDegreesShiftsRowsByAQuarter) {
  // An exact pixel permutation: I'(u, v) = I(v, 2c - u) is I rotated by +90 deg about (c, c).
  const int n = 121;
  const double c = 60.0;
  Image<float> img(n, n, 1), rot(n, n, 1);
  std::uint32_t s = 12345;
  for (auto& px : img.data) {
    s = s * 1664525u + 1013904223u;
    px = static_cast<float>((s >> 16) % 256);
  }
  for (int v = 0; v < n; ++v)
    for (int u = 0; u < n; ++u) rot.at(u, v) = img.at(v, static_cast<int>(2 * c) - u);
  const int angles = 168;  // divisible by 4
  const LogPolarMap map({c, c}, 60, angles, 58.0);
  const Image<float> a = resample_to_log_polar(img, map);
  const Image<float> b = resample_to_log_polar(rot, map);
  double worst = 0;
  for (int t = 0; t < angles; ++t)
    for (int col = 0; col < map.rings(); ++col)
      worst = std::max(worst, std::abs(double(b.at(col, t)) - a.at(col, (t - angles / 4 + angles) % angles)));
  EXPECT_LT(worst, 1e-3);
}

TEST(LogPolar, RotationByThetaShiftsRowsCyclically) {
  // FACTS.md sec. 4: a rotation of the input by alpha shifts rows by T alpha / 2 pi.
  const int w = 200, h = 187;
  const double cx = 99.4, cy = 92.8;
  const LogPolarMap map({cx, cy}, kHuiLogPolarRings, kHuiLogPolarAngles, 90.0);
  const Image<float> base = resample_to_log_polar(pattern_image(w, h, cx, cy, 0.0), map);
  for (const int shift : {1, 17, 60, 150}) {
    const double alpha = 2.0 * kPi * shift / map.angles();
    const Image<float> turned = resample_to_log_polar(pattern_image(w, h, cx, cy, alpha), map);
    double worst = 0, worst_unshifted = 0;
    for (int t = 0; t < map.angles(); ++t) {
      for (int col = 0; col < map.rings(); ++col) {
        const int src_row = ((t - shift) % map.angles() + map.angles()) % map.angles();
        worst = std::max(worst, std::abs(double(turned.at(col, t)) - base.at(col, src_row)));
        worst_unshifted = std::max(worst_unshifted, std::abs(double(turned.at(col, t)) - base.at(col, t)));
      }
    }
    // Only bilinear interpolation error remains (pattern amplitude ~65).
    EXPECT_LT(worst, 0.5) << "shift " << shift;
    EXPECT_GT(worst_unshifted, 2.0) << "shift " << shift;  // the shift is really needed
    std::printf("[ figures  ] rotation by %d rows: worst difference %.4f shifted, %.2f unshifted\n", shift,
                worst, worst_unshifted);
  }
}

TEST(LogPolar, MatchesOpenCvWarpPolarWithMaxRadiusPlusOne) {
  // FACTS.md sec. 4: warpPolar(WARP_POLAR_LOG) maps rho = M ln(r + 1), M = W / ln(maxRadius).
  // Our M = R / ln(r_max + 1), so r_max = maxRadius - 1 must reproduce it (up to OpenCV's 1/32 px
  // fixed-point bilinear interpolation).
  const int w = 200, h = 187;
  const double cx = 99.0, cy = 92.0, max_radius_cv = 80.0;
  const Image<float> src = pattern_image(w, h, cx, cy, 0.3);
  const LogPolarMap map({cx, cy}, kHuiLogPolarRings, kHuiLogPolarAngles, max_radius_cv - 1.0);
  const Image<float> ours = resample_to_log_polar(src, map);

  const cv::Mat src_mat(h, w, CV_32FC1, const_cast<float*>(src.data.data()));
  cv::Mat theirs;
  cv::warpPolar(src_mat, theirs, cv::Size(map.rings(), map.angles()), cv::Point2f(cx, cy), max_radius_cv,
                static_cast<int>(cv::INTER_LINEAR) | static_cast<int>(cv::WARP_POLAR_LOG));
  ASSERT_EQ(theirs.cols, map.rings());
  ASSERT_EQ(theirs.rows, map.angles());
  double worst = 0;
  for (int t = 0; t < map.angles(); ++t)
    for (int col = 0; col < map.rings(); ++col)
      worst = std::max(worst, std::abs(double(ours.at(col, t)) - theirs.at<float>(t, col)));
  EXPECT_LT(worst, 0.25);
}

TEST(LogPolar, BorderModes) {
  Image<float> img(20, 20, 1, 7.0f);
  const LogPolarMap map({10.0, 10.0}, 30, 40, 100.0);  // far beyond the image
  const Image<float> constant = resample_to_log_polar(img, map, LogPolarBorder::kConstant, -1.0f);
  const Image<float> replicate = resample_to_log_polar(img, map, LogPolarBorder::kReplicate);
  EXPECT_FLOAT_EQ(constant.at(0, 0), 7.0f);
  EXPECT_FLOAT_EQ(constant.at(29, 5), -1.0f);
  EXPECT_FLOAT_EQ(replicate.at(29, 5), 7.0f);
  EXPECT_EQ(constant.width, 30);
  EXPECT_EQ(constant.height, 40);
  EXPECT_THROW(resample_to_log_polar(Image<float>(4, 4, 2), map), std::invalid_argument);
  EXPECT_THROW(resample_to_log_polar(Image<float>(), map), std::invalid_argument);
}

TEST(LogPolar, DiscMaskBecomesAColumnBand) {
  const int n = 101;
  const double c = 50.0, r = 20.0;
  Image<std::uint8_t> mask(n, n, 1, 0);
  for (int v = 0; v < n; ++v)
    for (int u = 0; u < n; ++u) mask.at(u, v) = std::hypot(u - c, v - c) <= r ? 255 : 0;
  const LogPolarMap map({c, c}, 64, 90, 50.0);
  const Image<std::uint8_t> lp = resample_mask_to_log_polar(mask, map);
  const double edge = map.rho_of_radius(r);
  for (int t = 0; t < map.angles(); ++t) {
    for (int col = 0; col < map.rings(); ++col) {
      if (col < edge - 1.5) {
        EXPECT_EQ(lp.at(col, t), 255) << col << ", " << t;
      }
      if (col > edge + 1.5) {
        EXPECT_EQ(lp.at(col, t), 0) << col << ", " << t;
      }
    }
  }
}

TEST(LogPolar, PointsMapBackThroughTheInverse) {
  const LogPolarMap map({40.0, 30.0}, 50, 64, 40.0);
  const std::vector<Eigen::Vector2i> px = {{0, 0}, {10, 16}, {49, 63}};
  const auto out = log_polar_points_to_image(std::span<const Eigen::Vector2i>(px), map);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_NEAR((out[0] - map.centre()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((out[1] - map.from_log_polar(10, 16)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(out[1].x(), 40.0, 1e-9);  // 16 / 64 of a turn: straight down (+y)
  EXPECT_GT(out[1].y(), 30.0);
  const std::vector<Eigen::Vector2d> sub = {{10.5, 16.0}};
  const auto out2 = log_polar_points_to_image(std::span<const Eigen::Vector2d>(sub), map);
  EXPECT_NEAR((out2[0] - map.from_log_polar(10.5, 16.0)).norm(), 0.0, 1e-12);
}

TEST(LogPolar, BadMapThrows) {
  EXPECT_THROW(LogPolarMap({0, 0}, 0, 10, 10.0), std::invalid_argument);
  EXPECT_THROW(LogPolarMap({0, 0}, 10, 0, 10.0), std::invalid_argument);
  EXPECT_THROW(LogPolarMap({0, 0}, 10, 10, 0.0), std::invalid_argument);
  EXPECT_THROW(LogPolarMap({0, 0}, 10, 10, std::nan("")), std::invalid_argument);
}

TEST(ChromaSelection, PicksTheComponentWithTheLargerSpread) {
  // Red disc on grey: V (R - Y) varies most. Blue disc on grey: U (B - Y) varies most.
  for (const bool red : {true, false}) {
    ColourImage rgb(60, 50, 3, 128);
    for (int v = 0; v < 50; ++v) {
      for (int u = 0; u < 60; ++u) {
        if (std::hypot(u - 30, v - 25) > 12) continue;
        rgb.at(u, v, 0) = red ? 220 : 60;
        rgb.at(u, v, 1) = 60;
        rgb.at(u, v, 2) = red ? 60 : 220;
      }
    }
    const ChromaSelection sel = select_chroma_channel(rgb);
    EXPECT_EQ(sel.chosen, red ? ChromaChannel::kV : ChromaChannel::kU);
    EXPECT_GT(red ? sel.std_v : sel.std_u, red ? sel.std_u : sel.std_v);
    ASSERT_EQ(sel.channel.width, 60);
    ASSERT_EQ(sel.channel.height, 50);
    // BT.601 at the disc centre.
    const double R = rgb.at(30, 25, 0), G = rgb.at(30, 25, 1), B = rgb.at(30, 25, 2);
    const double Y = 0.299 * R + 0.587 * G + 0.114 * B;
    EXPECT_NEAR(sel.channel.at(30, 25), red ? 0.877 * (R - Y) : 0.492 * (B - Y), 1e-3);
    // Grey has no chroma.
    EXPECT_NEAR(sel.channel.at(0, 0), 0.0, 1e-3);
  }
}

TEST(ChromaSelection, WindowOffsetAndValidation) {
  ColourImage rgb(40, 30, 3, 100);
  rgb.at(12, 7, 0) = 250;  // a single red pixel
  const ChromaSelection sel = select_chroma_channel(rgb, PixelRect{10, 5, 20, 15});
  EXPECT_EQ(sel.channel.width, 20);
  EXPECT_EQ(sel.channel.height, 15);
  EXPECT_EQ(sel.chosen, ChromaChannel::kV);
  EXPECT_GT(sel.channel.at(2, 2), 50.0f);
  EXPECT_THROW(select_chroma_channel(rgb, PixelRect{30, 0, 20, 10}), std::invalid_argument);
  EXPECT_THROW(select_chroma_channel(rgb, PixelRect{0, 0, 0, 10}), std::invalid_argument);
  EXPECT_THROW(select_chroma_channel(rgb, PixelRect{-1, 0, 5, 5}), std::invalid_argument);
  EXPECT_THROW(select_chroma_channel(ColourImage(10, 10, 1)), std::invalid_argument);
}

}  // namespace log_polar_test
