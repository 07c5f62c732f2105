#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "twinrig/sim/photometric_camera.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace photometric_camera_test {

using namespace twinrig;
using perception::ColourImage;
using sim::PhotometricConfig;

namespace {

// Test-side random numbers (splitmix64): the same images on every standard library.
struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * 0x1.0p-53; }
};

// Every effect off, the model on: only the 8-bit rounding is left.
PhotometricConfig all_off() {
  PhotometricConfig c;
  c.enabled = true;
  c.blur = c.vignetting = c.auto_exposure = c.noise = c.quantise_raw = c.white_balance = c.bayer = c.tone_curve = c.jpeg = false;
  return c;
}

ColourImage flat(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  ColourImage img(w, h, 3);
  for (std::size_t i = 0; i < img.data.size(); i += 3) img.data[i] = r, img.data[i + 1] = g, img.data[i + 2] = b;
  return img;
}

ColourImage random_image(int w, int h, std::uint64_t seed) {
  ColourImage img(w, h, 3);
  SplitMix rng{seed};
  for (auto& c : img.data) c = static_cast<std::uint8_t>(rng.next() & 0xFF);
  return img;
}

// Smooth colours: low-frequency sinusoids per channel.
ColourImage smooth_image(int w, int h) {
  ColourImage img(w, h, 3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      for (int c = 0; c < 3; ++c)
        img.at(u, v, c) = static_cast<std::uint8_t>(std::lround(128 + 90 * std::sin(0.02 * u * (c + 1) + 0.015 * v * (3 - c))));
  return img;
}

// A test chart: 40 x 40 px flat patches, half of them grey, the others random colours, levels 8..248.
ColourImage chart(std::uint64_t seed) {
  ColourImage img(640, 480, 3);
  SplitMix rng{seed};
  for (int py = 0; py < img.height; py += 40)
    for (int px = 0; px < img.width; px += 40) {
      const double grey = rng.uniform();
      const bool is_grey = rng.uniform() < 0.5;
      std::uint8_t c[3];
      for (auto& x : c) {
        const double t = is_grey ? grey + 0.05 * (rng.uniform() - 0.5) : rng.uniform();
        x = static_cast<std::uint8_t>(std::clamp(static_cast<int>(std::lround(8 + 240 * t)), 0, 255));
      }
      for (int y = py; y < py + 40; ++y)
        for (int x = px; x < px + 40; ++x)
          for (int k = 0; k < 3; ++k) img.at(x, y, k) = c[k];
    }
  return img;
}

double psnr(const ColourImage& a, const ColourImage& b) {
  double se = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) se += std::pow(double(a.data[i]) - b.data[i], 2);
  return 10 * std::log10(255.0 * 255.0 / (se / a.data.size()));
}

ColourImage load_rgb(const std::filesystem::path& p) {
  cv::Mat bgr = cv::imread(p.string(), cv::IMREAD_COLOR), rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ColourImage img(rgb.cols, rgb.rows, 3);
  std::copy(rgb.datastart, rgb.dataend, img.data.begin());
  return img;
}

}  // namespace

TEST(PhotometricCamera, DisabledAndAllSwitchesOffAreIdentity) {
  const ColourImage in = random_image(160, 120, 7);
  ColourImage out = in;
  sim::PhotometricCamera off(PhotometricConfig{}, 1);
  off.apply(out, 0, 500);
  EXPECT_EQ(out, in);
  sim::PhotometricCamera none(all_off(), 1);
  for (int f = 0; f < 3; ++f) {
    out = in;
    none.apply(out, f, 500);
    EXPECT_EQ(out, in) << "frame " << f;
  }
}

TEST(PhotometricCamera, SameSeedSameBytes) {
  for (const auto& name : sim::photometric_preset_names()) {
    const ColourImage in = chart(3);
    ColourImage a = in, b = in, c = in;
    sim::PhotometricCamera ca(sim::photometric_preset(name), 11), cb(sim::photometric_preset(name), 11),
        cc(sim::photometric_preset(name), 12);
    ca.apply(a, 5, 525);
    cb.apply(b, 5, 525);
    cc.apply(c, 5, 525);
    EXPECT_EQ(a, b) << name;
    EXPECT_NE(a, c) << name << ": another seed must give other noise";
    // The next frame with the same state is reproducible too, and differs from frame 5.
    ColourImage a6 = in, b6 = in;
    ca.apply(a6, 6, 525);
    cb.apply(b6, 6, 525);
    EXPECT_EQ(a6, b6) << name;
    EXPECT_NE(a6, a) << name;
  }
}

// Shot noise (variance proportional to the signal, full_well electrons at full scale) plus read noise:
// var = x / full_well + (read / full_well)^2 in full-scale units, measured in linear light.
TEST(PhotometricCamera, NoiseFollowsPoissonGaussianLaw) {
  PhotometricConfig c = all_off();
  c.noise = true;
  c.full_well_e = 1000.0;
  c.read_noise_e = 5.0;
  // Levels clear of clipping at 0 and at full scale (3 sigma) at both gains.
  for (int code : {60, 110, 160}) {
    for (double gain : {1.0, 2.0}) {
      c.analog_gain = gain;
      sim::PhotometricCamera cam(c, 3);
      ColourImage img = flat(640, 480, static_cast<std::uint8_t>(code), static_cast<std::uint8_t>(code), static_cast<std::uint8_t>(code));
      cam.apply(img, 0, 525);
      double s = 0, s2 = 0;
      for (std::uint8_t v : img.data) {
        const double l = sim::srgb_to_linear(v / 255.0);
        s += l, s2 += l * l;
      }
      const double n = static_cast<double>(img.data.size()), mean = s / n, var = s2 / n - mean * mean;
      const double x = gain * sim::srgb_to_linear(code / 255.0);
      const double expected = gain * x / c.full_well_e + std::pow(gain * c.read_noise_e / c.full_well_e, 2);
      EXPECT_NEAR(mean, x, 0.01 * x + 0.002) << "code " << code << " gain " << gain;
      EXPECT_NEAR(var / expected, 1.0, 0.06) << "code " << code << " gain " << gain << ": var " << var << " expected " << expected;
    }
  }
}

TEST(PhotometricCamera, BayerRoundTripOfSmoothImage) {
  for (auto pattern : {sim::BayerPattern::kRggb, sim::BayerPattern::kBggr, sim::BayerPattern::kGrbg, sim::BayerPattern::kGbrg}) {
    for (auto method : {sim::DemosaicMethod::kBilinear, sim::DemosaicMethod::kEdgeAware}) {
      PhotometricConfig c = all_off();
      c.bayer = true;
      c.pattern = pattern;
      c.demosaic = method;
      sim::PhotometricCamera cam(c, 1);
      const ColourImage in = smooth_image(320, 240);
      ColourImage out = in;
      cam.apply(out, 0, 300);
      double sum = 0, worst = 0;
      std::size_t n = 0;
      for (int v = 2; v < in.height - 2; ++v)
        for (int u = 2; u < in.width - 2; ++u)
          for (int k = 0; k < 3; ++k) {
            const double d = std::abs(double(out.at(u, v, k)) - in.at(u, v, k));
            sum += d, worst = std::max(worst, d), ++n;
          }
      EXPECT_LT(sum / n, 1.0) << "pattern " << static_cast<int>(pattern) << " method " << static_cast<int>(method);
      EXPECT_LE(worst, 6.0) << "pattern " << static_cast<int>(pattern) << " method " << static_cast<int>(method);
    }
  }
}

TEST(PhotometricCamera, WhiteBalanceGainsScaleLinearChannels) {
  PhotometricConfig c = all_off();
  c.white_balance = true;
  c.white_balance_gains = {1.25, 1.0, 0.8};
  sim::PhotometricCamera cam(c, 1);
  ColourImage img = flat(64, 48, 150, 150, 150);
  cam.apply(img, 0, 100);
  const double x = sim::srgb_to_linear(150 / 255.0);
  for (int k = 0; k < 3; ++k) {
    const double got = sim::srgb_to_linear(img.at(10, 10, k) / 255.0);
    EXPECT_NEAR(got / x, c.white_balance_gains[k], 0.01) << "channel " << k;
  }
}

// A Kinect never delivers 0 or 255 (both real sets stop at 1 and 254): its preset clips black and white
// there; the default range keeps them. And every channel reaches full output, the most sensitive filter's too.
TEST(PhotometricCamera, TheDevicesOutputRangeClipsBlackAndWhite) {
  ColourImage chart(64, 32, 3);
  for (int v = 0; v < 32; ++v)
    for (int u = 0; u < 64; ++u)
      for (int k = 0; k < 3; ++k) chart.at(u, v, k) = u < 32 ? 0 : 255;
  PhotometricConfig c = all_off();
  c.white_balance = true;
  c.channel_response = {1.3, 1.0, 0.2};
  for (const auto& [lo, hi] : {std::pair<int, int>{0, 255}, std::pair<int, int>{1, 254}}) {
    c.output_min = lo, c.output_max = hi;
    ColourImage img = chart;
    sim::PhotometricCamera(c, 1).apply(img, 0, 100);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(img.at(10, 10, k), lo) << "channel " << k;
      EXPECT_EQ(img.at(50, 10, k), hi) << "channel " << k;
    }
  }
  const PhotometricConfig kinect = sim::photometric_preset("kinect_v1");
  EXPECT_EQ(kinect.output_min, 1);
  EXPECT_EQ(kinect.output_max, 254);
  c.output_min = 200, c.output_max = 100;
  EXPECT_THROW(sim::validate(c), std::invalid_argument);
}

TEST(PhotometricCamera, LowerJpegQualityLowersPsnr) {
  const ColourImage in = chart(5);
  ColourImage noisy = in;
  {
    PhotometricConfig c = all_off();
    c.noise = true;
    c.full_well_e = 2000;
    sim::PhotometricCamera(c, 2).apply(noisy, 0, 525);
  }
  double previous = 1e9;
  for (int q : {95, 75, 40, 10}) {
    PhotometricConfig c = all_off();
    c.jpeg = true;
    c.jpeg_quality = q;
    ColourImage out = noisy;
    sim::PhotometricCamera(c, 2).apply(out, 0, 525);
    const double p = psnr(out, noisy);
    EXPECT_LT(p, previous) << "quality " << q;
    previous = p;
  }
  EXPECT_LT(previous, 35.0);
}

TEST(PhotometricCamera, VignettingDarkensCornersByCos4) {
  PhotometricConfig c = all_off();
  c.vignetting = true;
  c.vignetting_strength = 1.0;
  sim::PhotometricCamera cam(c, 1);
  ColourImage img = flat(641, 481, 200, 200, 200);
  const double f = 400;
  cam.apply(img, 0, f);
  const double x = sim::srgb_to_linear(200 / 255.0);
  EXPECT_EQ(img.at(320, 240, 1), 200);
  const double r2 = 320.0 * 320.0 + 240.0 * 240.0, cos4 = std::pow(1.0 / (1.0 + r2 / (f * f)), 2);
  EXPECT_NEAR(sim::srgb_to_linear(img.at(0, 0, 1) / 255.0) / x, cos4, 0.01);
}

TEST(PhotometricCamera, AutoExposureConvergesToTarget) {
  PhotometricConfig c = all_off();
  c.auto_exposure = true;
  c.ae_target = 0.18;
  c.ae_speed = 0.5;
  sim::PhotometricCamera cam(c, 1);
  const ColourImage dim = flat(160, 120, 60, 60, 60);  // linear 0.045
  for (int f = 0; f < 25; ++f) {
    ColourImage img = dim;
    cam.apply(img, f, 150);
  }
  EXPECT_NEAR(cam.last_mean_luminance(), 0.18, 0.18 * 0.01);
  EXPECT_NEAR(cam.exposure(), 0.18 / sim::srgb_to_linear(60 / 255.0), 0.05);
  // A brighter scene: the loop comes back down, damped (no overshoot below the target).
  const ColourImage bright = flat(160, 120, 200, 200, 200);
  double previous = 1.0;
  for (int f = 25; f < 50; ++f) {
    ColourImage img = bright;
    cam.apply(img, f, 150);
    if (f > 26) {
      EXPECT_LE(cam.last_mean_luminance(), previous + 1e-12);
    }
    EXPECT_GE(cam.last_mean_luminance(), 0.18 * 0.99);
    previous = cam.last_mean_luminance();
  }
  EXPECT_NEAR(previous, 0.18, 0.18 * 0.02);
}

TEST(PhotometricCamera, ToneCurveKeepsBlackMidGreyAndWhite) {
  PhotometricConfig c = all_off();
  c.tone_curve = true;
  c.tone_contrast = 0.6;
  c.tone_knee = 0.7;
  c.tone_knee_slope = 0.5;
  sim::PhotometricCamera cam(c, 1);
  ColourImage img(4, 1, 3);
  const std::uint8_t in[4] = {0, 64, 200, 255};
  for (int u = 0; u < 4; ++u)
    for (int k = 0; k < 3; ++k) img.at(u, 0, k) = in[u];
  cam.apply(img, 0, 100);
  EXPECT_EQ(img.at(0, 0), 0);
  EXPECT_EQ(img.at(3, 0), 255);
  // c > 0 steepens the ends and lifts the shadows; the knee rescales everything below it by
  // 1 / (k + (1 - k) s); the curve stays monotonic.
  EXPECT_GT(img.at(1, 0), 64 / (0.7 + 0.3 * 0.5));
  EXPECT_LT(img.at(1, 0), img.at(2, 0));
  EXPECT_LT(img.at(2, 0), 255);
  // Without the knee, mid-grey stays.
  c.tone_knee = c.tone_knee_slope = 1.0;
  sim::PhotometricCamera mid(c, 1);
  ColourImage grey = flat(4, 4, 128, 128, 128);
  mid.apply(grey, 0, 100);
  EXPECT_NEAR(grey.at(1, 1), 128, 1);
}

TEST(PhotometricCamera, PresetsAndValidation) {
  for (const auto& name : sim::photometric_preset_names()) {
    const PhotometricConfig c = sim::photometric_preset(name);
    EXPECT_TRUE(c.enabled) << name;
    EXPECT_NO_THROW(sim::validate(c)) << name;
  }
  EXPECT_TRUE(sim::photometric_preset("webcam").jpeg);
  EXPECT_FALSE(sim::photometric_preset("kinect_v1").jpeg);
  EXPECT_THROW(sim::photometric_preset("kinect_v2"), std::invalid_argument);
  PhotometricConfig bad = all_off();
  bad.jpeg_quality = 0;
  EXPECT_THROW(sim::PhotometricCamera(bad, 1), std::invalid_argument);
  bad = all_off();
  bad.vignetting_strength = 1.5;
  EXPECT_THROW(sim::validate(bad), std::invalid_argument);
}

TEST(NoiseCurve, MeasuresKnownNoiseOnFlatPatches) {
  // Flat patches with added Gaussian noise of 3 levels (Box-Muller on the test's generator).
  ColourImage img = chart(9);
  SplitMix rng{4};
  for (auto& v : img.data) {
    const double u1 = rng.uniform() + 1e-12, u2 = rng.uniform();
    const double n = 3.0 * std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
    v = static_cast<std::uint8_t>(std::clamp(std::lround(v + n), 1L, 254L));
  }
  sim::NoiseCurve curve;
  curve.add(img);
  int used = 0;
  for (const auto& b : curve.bins()) {
    if (b.blocks < 50) continue;
    ++used;
    EXPECT_NEAR(b.median_std, 3.0, 0.25) << "bin " << b.lo;
  }
  EXPECT_GE(used, 8);
}

// ---------------------------------------------------------------------------------------------
// Twin against reality: noise std against mean level on flat patches of real frames and of twin
// frames (the test chart through the matching preset, auto exposure off). Bins compared: those with
// >= 200 real and >= 100 twin blocks, the lowest and highest bins (clipping) excluded.

namespace {

struct CurveComparison {
  std::vector<sim::NoiseCurveBin> real, twin;
  double worst = 0;  // largest |twin / real - 1| over compared bins
  double mean_log_ratio = 0;  // mean of log(twin / real) over compared bins (the overall level)
  int compared = 0;
};

bool compared_bin(const CurveComparison& c, std::size_t i) {
  return i > 0 && i + 1 < c.real.size() && c.real[i].blocks >= 200 && c.twin[i].blocks >= 100;
}

// Blanks (sets to 0, which NoiseCurve skips as clipped) every 8 x 8 block whose mean differs from the
// same block of `background` by 6 levels or more in a channel: what is left is the empty wall.
void keep_background_only(ColourImage& img, const ColourImage& background) {
  for (int by = 0; by + 8 <= img.height; by += 8)
    for (int bx = 0; bx + 8 <= img.width; bx += 8) {
      double d[3] = {0, 0, 0};
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
          for (int k = 0; k < 3; ++k) d[k] += double(img.at(bx + x, by + y, k)) - background.at(bx + x, by + y, k);
      if (std::abs(d[0]) < 6 * 64 && std::abs(d[1]) < 6 * 64 && std::abs(d[2]) < 6 * 64) continue;
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
          for (int k = 0; k < 3; ++k) img.at(bx + x, by + y, k) = 0;
    }
}

// The mean colours of the flat 8 x 8 blocks of `images`: every channel's plane-fit slope within 0.5
// levels/px (NoiseCurve's flatness test) and no channel at 0 (blanked by keep_background_only).
std::vector<std::array<std::uint8_t, 3>> flat_block_colours(const std::vector<ColourImage>& images) {
  std::vector<std::array<std::uint8_t, 3>> out;
  for (const ColourImage& img : images)
    for (int by = 0; by + 8 <= img.height; by += 8)
      for (int bx = 0; bx + 8 <= img.width; bx += 8) {
        std::array<std::uint8_t, 3> colour{};
        bool flat = true;
        for (int k = 0; k < 3 && flat; ++k) {
          double sum = 0, sx = 0, sy = 0;
          int lowest = 255;
          for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
              const int v = img.at(bx + x, by + y, k);
              sum += v, sx += (x - 3.5) * v, sy += (y - 3.5) * v;
              lowest = std::min(lowest, v);
            }
          flat = lowest > 0 && std::abs(sx / 336.0) <= 0.5 && std::abs(sy / 336.0) <= 0.5;
          colour[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(std::lround(sum / 64));
        }
        if (flat) out.push_back(colour);
      }
  return out;
}

// A test chart of 40 x 40 px flat patches whose colours are drawn from `colours`.
ColourImage chart_of(const std::vector<std::array<std::uint8_t, 3>>& colours, std::uint64_t seed) {
  ColourImage img(640, 480, 3);
  SplitMix rng{seed};
  for (int py = 0; py < img.height; py += 40)
    for (int px = 0; px < img.width; px += 40) {
      const auto& c = colours[static_cast<std::size_t>(rng.uniform() * static_cast<double>(colours.size())) % colours.size()];
      for (int y = py; y < py + 40; ++y)
        for (int x = px; x < px + 40; ++x)
          for (int k = 0; k < 3; ++k) img.at(x, y, k) = c[static_cast<std::size_t>(k)];
    }
  return img;
}

// `background`: when not empty, only the blocks where a frame shows it are measured.
CurveComparison compare_with_real(const std::filesystem::path& folder, const std::string& ext, const std::string& preset,
                                  const std::filesystem::path& background = {}) {
  CurveComparison out;
  PhotometricConfig c = sim::photometric_preset(preset);
  // Both curves leave out blocks clipped at the device's range ends (a Kinect's 1 and 254: the real frames' too).
  sim::NoiseCurve real(16, 8, 0.5, 0.5, c.output_min, c.output_max), twin(16, 8, 0.5, 0.5, c.output_min, c.output_max);
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(folder))
    if (e.path().extension() == ext) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  const ColourImage bg = background.empty() ? ColourImage{} : load_rgb(background);
  std::vector<ColourImage> images;
  for (const auto& f : files) {
    images.push_back(load_rgb(f));
    if (!bg.empty()) keep_background_only(images.back(), bg);
    real.add(images.back());
  }
  // The twin's charts take their colours from the real set's flat blocks, so that both curves mix
  // channels and levels alike within a bin.
  const auto colours = flat_block_colours(images);
  c.auto_exposure = false;
  sim::PhotometricCamera cam(c, 1);
  for (int f = 0; f < 60; ++f) {
    ColourImage img = chart_of(colours, 100 + f);
    cam.apply(img, f, 525);
    twin.add(img);
  }
  out.real = real.bins(), out.twin = twin.bins();
  for (std::size_t i = 0; i < out.real.size(); ++i) {
    std::printf("  %s %3.0f-%3.0f  real %7lld blocks %5.2f   twin %6lld blocks %5.2f   %s%.3f\n", preset.c_str(), out.real[i].lo,
                out.real[i].hi, static_cast<long long>(out.real[i].blocks), out.real[i].median_std,
                static_cast<long long>(out.twin[i].blocks), out.twin[i].median_std, compared_bin(out, i) ? "ratio " : "(not compared) ",
                out.real[i].median_std > 0 ? out.twin[i].median_std / out.real[i].median_std : 0.0);
    if (!compared_bin(out, i)) continue;
    out.worst = std::max(out.worst, std::abs(out.twin[i].median_std / out.real[i].median_std - 1));
    out.mean_log_ratio += std::log(out.twin[i].median_std / out.real[i].median_std);
    ++out.compared;
  }
  if (out.compared > 0) out.mean_log_ratio /= out.compared;
  return out;
}

// Both curves of both devices in one PNG (regenerated by TWINRIG_WRITE_PLOT=1, see docs/camera_model.md).
void plot(const std::vector<std::pair<std::string, CurveComparison>>& sets, const std::filesystem::path& file) {
  const int pw = 520, ph = 360, m = 50;
  cv::Mat img(ph + 2 * m, static_cast<int>(sets.size()) * (pw + m) + m, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const auto& cmp = sets[s].second;
    const int x0 = m + static_cast<int>(s) * (pw + m), y0 = m + ph;
    double ymax = 1;
    for (std::size_t i = 0; i < cmp.real.size(); ++i)
      if (cmp.real[i].blocks > 0) ymax = std::max({ymax, cmp.real[i].median_std * 1.2, cmp.twin[i].median_std * 1.2});
    ymax = std::ceil(ymax);
    const auto px = [&](double level, double sd) { return cv::Point(x0 + static_cast<int>(level / 256.0 * pw), y0 - static_cast<int>(sd / ymax * ph)); };
    cv::rectangle(img, cv::Point(x0, y0 - ph), cv::Point(x0 + pw, y0), cv::Scalar(0, 0, 0));
    for (int l = 0; l <= 256; l += 32) {
      cv::line(img, px(l, 0), px(l, 0) + cv::Point(0, 5), cv::Scalar(0, 0, 0));
      cv::putText(img, std::to_string(l), px(l, 0) + cv::Point(-10, 20), cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 0, 0));
    }
    for (int t = 0; t <= static_cast<int>(ymax); ++t) {
      cv::line(img, px(0, t), px(0, t) - cv::Point(5, 0), cv::Scalar(0, 0, 0));
      cv::putText(img, std::to_string(t), px(0, t) - cv::Point(25, -5), cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 0, 0));
    }
    for (int which = 0; which < 2; ++which) {
      const auto& bins = which == 0 ? cmp.real : cmp.twin;
      const cv::Scalar colour = which == 0 ? cv::Scalar(40, 40, 200) : cv::Scalar(200, 90, 20);  // BGR: real red, twin blue
      cv::Point last(-1, -1);
      for (std::size_t i = 0; i < bins.size(); ++i) {
        if (cmp.real[i].blocks < 200 || cmp.twin[i].blocks < 100) {
          last = cv::Point(-1, -1);
          continue;
        }
        const cv::Point p = px((bins[i].lo + bins[i].hi) / 2, bins[i].median_std);
        cv::circle(img, p, 4, colour, compared_bin(cmp, i) ? cv::FILLED : 1);
        if (last.x >= 0) cv::line(img, last, p, colour, 2);
        last = p;
      }
    }
    cv::putText(img, sets[s].first, cv::Point(x0, m - 25), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, "real", cv::Point(x0 + 10, y0 - ph + 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(40, 40, 200), 1);
    cv::putText(img, "twin", cv::Point(x0 + 60, y0 - ph + 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(200, 90, 20), 1);
    cv::putText(img, "block mean (8-bit level)", cv::Point(x0 + pw / 2 - 90, y0 + 40), cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 0, 0));
    cv::putText(img, "std", cv::Point(x0 - 45, y0 - ph - 8), cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 0, 0));
  }
  cv::Mat rgb = img;
  cv::imwrite(file.string(), rgb);
}

}  // namespace

TEST(PhotometricReal, NoiseCurvesMatchRealFrames) {
  const std::filesystem::path real = std::filesystem::path(TWINRIG_SOURCE_DIR "/../shared/real");
  const auto kinect = real / "kinect_tum_fr1" / "rgb", webcam = real / "hands_plain_wall";
  if (!std::filesystem::is_directory(kinect) || !std::filesystem::is_directory(webcam))
    GTEST_SKIP() << "real frames not found (" << kinect << ", " << webcam
                 << "): the twin-against-reality noise check needs ../shared/real beside the project";
  std::vector<std::pair<std::string, CurveComparison>> sets;
  sets.emplace_back("Kinect v1 (TUM fr1, 30 frames) vs kinect_v1", compare_with_real(kinect, ".png", "kinect_v1"));
  sets.emplace_back("webcam (EPSRC-NUMBERS set 1, wall, 151 JPEGs) vs webcam", compare_with_real(webcam, ".jpg", "webcam", webcam / "background.jpg"));
  // The aim is 10 % in every bin. The webcam preset reaches it; the Kinect preset reaches it on the
  // overall level but not bin by bin: the real Kinect curve has steps (80-96 low, 112-160 high, a drop at
  // 160) that persist in the lower quantiles and that a smooth sensor and tone model does not follow. Its
  // bound is what the preset achieves, so that a change for the worse fails (docs/camera_model.md,
  // "Check against real frames").
  const double worst_bound[] = {0.25, 0.10};
  for (std::size_t s = 0; s < sets.size(); ++s) {
    const auto& [name, cmp] = sets[s];
    EXPECT_GE(cmp.compared, 3) << name;
    EXPECT_LE(std::abs(std::exp(cmp.mean_log_ratio) - 1), 0.10) << name << ": the overall noise level is off by more than 10 %";
    EXPECT_LE(cmp.worst, worst_bound[s]) << name << ": a bin's twin noise differs from the real one by more than "
                                         << 100 * worst_bound[s] << " %";
    std::printf("  %s: %d bins compared, mean ratio %.3f, worst |ratio - 1| %.3f\n", name.c_str(), cmp.compared,
                std::exp(cmp.mean_log_ratio), cmp.worst);
  }
  if (std::getenv("TWINRIG_WRITE_PLOT")) plot(sets, TWINRIG_SOURCE_DIR "/docs/photometric_noise.png");
}

}  // namespace photometric_camera_test
