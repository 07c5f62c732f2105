#include "twinrig/sim/photometric_camera.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <exception>
#include <stdexcept>
#include <thread>

#include "counter_random.hpp"
#include "parallel_rows.hpp"
#include "twinrig/perception/image_codec.hpp"

namespace twinrig::sim {

double srgb_to_linear(double e) {
  e = std::clamp(e, 0.0, 1.0);
  return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
}

double linear_to_srgb(double l) {
  l = std::clamp(l, 0.0, 1.0);
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

// Presets. Sources and the measurement that set the noise figures: docs/camera_model.md,
// "Photometric colour model".
PhotometricConfig photometric_preset(std::string_view name) {
  PhotometricConfig c;
  c.enabled = true;
  if (name == "kinect_v1" || name == "xtion") {
    // Kinect v1 colour: 640x480 raw Bayer stream demosaiced on the host; no compression. The ASUS Xtion
    // Pro Live has the same PrimeSense PS1080 pipeline and no real frames here to measure, so it keeps
    // the Kinect's figures.
    c.blur_sigma_px = 0.8;
    c.vignetting_strength = 0.5;
    c.auto_exposure = true;
    c.full_well_e = 2000.0;
    c.read_noise_e = 0.0;
    c.tone_contrast = -0.4;
    c.adc_bits = 10;
    c.pattern = BayerPattern::kGrbg;
    c.demosaic = DemosaicMethod::kBilinear;
    c.white_balance_gains = {1.0, 1.0, 1.0};
    c.output_min = 1, c.output_max = 254;  // never 0 or 255 in either real Kinect set
    c.jpeg = false;
  } else if (name == "webcam") {
    // UVC webcam streaming MJPEG; quality 95 with 4:2:0 chroma, as the real set's files are coded.
    c.blur_sigma_px = 0.8;
    c.vignetting_strength = 0.4;
    c.auto_exposure = true;
    c.full_well_e = 50000.0;
    c.read_noise_e = 150.0;
    c.tone_contrast = 0.7;
    c.adc_bits = 10;
    c.pattern = BayerPattern::kRggb;
    c.demosaic = DemosaicMethod::kBilinear;
    c.jpeg = true;
    c.jpeg_quality = 95;
  } else {
    throw std::invalid_argument("unknown photometric preset '" + std::string(name) + "'");
  }
  return c;
}

const std::vector<std::string>& photometric_preset_names() {
  static const std::vector<std::string> names{"kinect_v1", "xtion", "webcam"};
  return names;
}

void validate(const PhotometricConfig& c) {
  const auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(what);
  };
  need(c.blur_sigma_px >= 0 && c.blur_sigma_px <= 20, "blur_sigma_px must be in [0, 20]");
  need(c.vignetting_strength >= 0 && c.vignetting_strength <= 1, "vignetting_strength must be in [0, 1]");
  need(c.exposure > 0 && std::isfinite(c.exposure), "exposure must be > 0");
  need(c.analog_gain >= 1 && c.analog_gain <= 64, "analog_gain must be in [1, 64]");
  need(c.ae_target > 0 && c.ae_target < 1, "ae_target must be in (0, 1)");
  need(c.ae_speed > 0 && c.ae_speed <= 1, "ae_speed must be in (0, 1]");
  need(c.exposure_min > 0 && c.exposure_min <= c.exposure_max, "exposure_min must be > 0 and <= exposure_max");
  need(c.full_well_e >= 1 && c.full_well_e <= 1e7, "full_well_e must be in [1, 1e7]");
  need(c.read_noise_e >= 0 && c.read_noise_e <= 1e4, "read_noise_e must be in [0, 1e4]");
  need(c.adc_bits >= 8 && c.adc_bits <= 16, "adc_bits must be in 8..16");
  for (double g : c.white_balance_gains) need(g > 0 && g <= 8, "white_balance_gains must be in (0, 8]");
  for (double r : c.channel_response) need(r > 0 && r <= 4, "channel_response must be in (0, 4]");
  need(c.tone_contrast >= -1 && c.tone_contrast <= 1, "tone_contrast must be in [-1, 1]");
  need(c.tone_knee > 0 && c.tone_knee <= 1, "tone_knee must be in (0, 1]");
  need(c.tone_knee_slope > 0 && c.tone_knee_slope <= 1, "tone_knee_slope must be in (0, 1]");
  need(c.jpeg_quality >= 1 && c.jpeg_quality <= 100, "jpeg_quality must be in 1..100");
  need(c.output_min >= 0 && c.output_min < c.output_max && c.output_max <= 255, "output_min and output_max must satisfy 0 <= min < max <= 255");
  need(c.exposure_time_s > 0 && c.exposure_time_s <= 1, "exposure_time_s must be in (0, 1]");
  need(c.motion_blur_samples >= 2 && c.motion_blur_samples <= 32, "motion_blur_samples must be in 2..32");
}

namespace {

constexpr int kRawMax = 65535;

// The responses are relative: the most sensitive filter saturates at full scale, and the white balance
// gains of the others (at least 1) bring every channel to full output there, as a camera's do.
double max_response(const PhotometricConfig& c) {
  return std::max({c.channel_response[0], c.channel_response[1], c.channel_response[2]});
}

// Colour (0 = R, 1 = G, 2 = B) of the filter over pixel (u, v).
int cfa_colour(BayerPattern p, int u, int v) {
  static constexpr int kCells[4][4] = {{0, 1, 1, 2}, {2, 1, 1, 0}, {1, 0, 2, 1}, {1, 2, 0, 1}};
  return kCells[static_cast<int>(p)][(v & 1) * 2 + (u & 1)];
}

int demosaic_code(BayerPattern p, DemosaicMethod m) {
  const bool ea = m == DemosaicMethod::kEdgeAware;
  switch (p) {
    case BayerPattern::kRggb: return ea ? cv::COLOR_BayerRGGB2RGB_EA : cv::COLOR_BayerRGGB2RGB;
    case BayerPattern::kBggr: return ea ? cv::COLOR_BayerBGGR2RGB_EA : cv::COLOR_BayerBGGR2RGB;
    case BayerPattern::kGrbg: return ea ? cv::COLOR_BayerGRBG2RGB_EA : cv::COLOR_BayerGRBG2RGB;
    case BayerPattern::kGbrg: return ea ? cv::COLOR_BayerGBRG2RGB_EA : cv::COLOR_BayerGBRG2RGB;
  }
  return cv::COLOR_BayerRGGB2RGB;
}

}  // namespace

const std::array<float, 256>& linear_of_srgb_code() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = static_cast<float>(srgb_to_linear(i / 255.0));
    return t;
  }();
  return table;
}

namespace {

// Per-frame constants of the exposure, sensor and ADC stage.
struct ExposeParams {
  const float* sigma = nullptr;    // noise std by signal step (kSigmaSteps + 1 entries)
  const float* normals = nullptr;  // the 2^16-entry normal table
  std::uint64_t key = 0;           // counter key of (seed, frame)
  float scale = 1, to_levels = 1, to_raw = 1;
  std::array<float, 3> response{1, 1, 1};  // raw sensitivity per colour
  BayerPattern pattern = BayerPattern::kRggb;
  int w = 0;
};
constexpr int kSigmaSteps = 4095;

// One row of the exposure, sensor and ADC stage: exposure x gain x vignetting, the colour filter
// array (Mosaic), Poisson-Gaussian noise (Noise), saturation, the ADC (Quantise), stored at 16 bits.
// Returns the row's summed luminance of the exposed signal before noise (pixel order: deterministic).
template <bool Mosaic, bool Noise, bool Quantise>
float expose_row(const ExposeParams& p, int v, const float* in, const float* vig, std::uint16_t* out) {
  const float* const sigma = p.sigma;
  const float* const normals = p.normals;
  const float to_levels = p.to_levels, to_raw = p.to_raw;
  const auto sample = [=](float s, float n) {
    if constexpr (Noise) s += sigma[static_cast<int>(std::clamp(s, 0.0f, 1.0f) * kSigmaSteps + 0.5f)] * n;
    s = std::clamp(s, 0.0f, 1.0f);
    // s >= 0: adding 0.5 and truncating rounds to nearest.
    if constexpr (Quantise) return static_cast<std::uint16_t>(static_cast<float>(static_cast<int>(s * to_levels + 0.5f)) * to_raw + 0.5f);
    return static_cast<std::uint16_t>(s * kRawMax + 0.5f);
  };
  const std::size_t row0 = static_cast<std::size_t>(v) * p.w;
  const int col_even = cfa_colour(p.pattern, 0, v), col_odd = cfa_colour(p.pattern, 1, v);
  float lum = 0;
  std::uint64_t bits = 0;
  for (int u = 0; u < p.w; ++u) {
    const float g = vig ? p.scale * vig[u] : p.scale;
    const float* x = in + 3 * u;
    lum += 0.2126f * std::min(x[0] * g, 1.0f) + 0.7152f * std::min(x[1] * g, 1.0f) + 0.0722f * std::min(x[2] * g, 1.0f);
    if constexpr (Mosaic) {
      // One hash gives the normal draws of four neighbouring samples.
      if constexpr (Noise)
        if ((u & 3) == 0) bits = detail::counter_bits(p.key, (row0 + u) >> 2, 0);
      const int colour = (u & 1) ? col_odd : col_even;
      out[u] = sample(x[colour] * g * p.response[colour], normals[(bits >> (16 * (u & 3))) & 0xFFFF]);
    } else {
      if constexpr (Noise) bits = detail::counter_bits(p.key, row0 + u, 1);
      out[3 * u] = sample(x[0] * g * p.response[0], normals[bits & 0xFFFF]);
      out[3 * u + 1] = sample(x[1] * g * p.response[1], normals[(bits >> 16) & 0xFFFF]);
      out[3 * u + 2] = sample(x[2] * g * p.response[2], normals[(bits >> 32) & 0xFFFF]);
    }
  }
  return lum;
}

}  // namespace

struct PhotometricCamera::Buffers {
  cv::Mat linear;    // CV_32FC3, linear light
  cv::Mat raw;       // CV_16UC1 mosaic or CV_16UC3, full scale = 65535
  cv::Mat rgb16;     // CV_16UC3 demosaiced
  cv::Mat vignette;  // CV_32FC1 relative illumination
  int vignette_w = 0, vignette_h = 0;
  double vignette_focal = 0, vignette_strength = -1;
  std::vector<double> row_luminance;
  std::array<float, kSigmaSteps + 1> sigma{};  // noise std by signal step
  std::array<std::vector<std::uint8_t>, 2> jpeg;  // coded strips
};

PhotometricCamera::PhotometricCamera(PhotometricConfig config, std::uint64_t seed)
    : config_(config), seed_(seed), exposure_(config.exposure), buffers_(new Buffers) {
  validate(config_);
  exposure_ = std::clamp(config_.exposure, config_.exposure_min, config_.exposure_max);
  if (!config_.auto_exposure) exposure_ = config_.exposure;
  // Camera processing after the raw read-out: white-balance gain, sRGB encoding, the tone curve and
  // 8-bit rounding, one table per channel.
  const double k = config_.tone_curve ? config_.tone_contrast : 0.0;
  const double knee = config_.tone_knee, knee_slope = config_.tone_knee_slope;
  const double knee_scale = config_.tone_curve ? 1.0 / (knee + (1 - knee) * knee_slope) : 1.0;
  const double top = max_response(config_);
  for (int c = 0; c < 3; ++c) {
    // The white balance divides out the channel's raw response, and applies its own error on top.
    const double g = (config_.white_balance ? config_.white_balance_gains[c] : 1.0) * top / config_.channel_response[c];
    const auto level_of = [&](int x) {
      const double e = linear_to_srgb(g * x / double(kRawMax));
      double y = e - k * e * (1 - e) * (2 * e - 1);
      if (config_.tone_curve && y > knee) y = knee + (y - knee) * knee_slope;
      const long level = std::lround(255.0 * std::min(1.0, y * knee_scale));
      return static_cast<std::uint8_t>(std::clamp<long>(level, config_.output_min, config_.output_max));
    };
    // The chain is monotonic in the raw value (|tone_contrast| <= 1 keeps the curve rising), so the table is
    // at most 256 runs of one level: each run's end is found by bisection, a few thousand evaluations of
    // the curve instead of 65,536 (the calibration builds a camera per evaluation of its fit).
    std::vector<std::uint8_t>& lut = encode_lut_[c];
    lut.resize(kRawMax + 1);
    for (int x = 0; x <= kRawMax;) {
      const std::uint8_t level = level_of(x);
      int lo = x, hi = kRawMax + 1;  // level_of(lo) == level; hi: past the run
      while (hi - lo > 1) {
        const int mid = lo + (hi - lo) / 2;
        (level_of(mid) == level ? lo : hi) = mid;
      }
      std::fill(lut.begin() + x, lut.begin() + hi, level);
      x = hi;
    }
  }
}

PhotometricCamera::~PhotometricCamera() { delete buffers_; }
PhotometricCamera::PhotometricCamera(PhotometricCamera&& o) noexcept
    : config_(o.config_), seed_(o.seed_), exposure_(o.exposure_), last_mean_luminance_(o.last_mean_luminance_),
      encode_lut_(std::move(o.encode_lut_)), buffers_(o.buffers_) {
  o.buffers_ = nullptr;
}
PhotometricCamera& PhotometricCamera::operator=(PhotometricCamera&& o) noexcept {
  if (this != &o) {
    delete buffers_;
    config_ = o.config_, seed_ = o.seed_, exposure_ = o.exposure_, last_mean_luminance_ = o.last_mean_luminance_;
    encode_lut_ = std::move(o.encode_lut_);
    buffers_ = o.buffers_;
    o.buffers_ = nullptr;
  }
  return *this;
}

void PhotometricCamera::apply(perception::ColourImage& image, std::int64_t frame, double focal_px) {
  if (!config_.enabled || image.empty()) return;
  if (image.channels != 3) throw std::invalid_argument("photometric model: expected a 3-channel RGB image");
  const PhotometricConfig& c = config_;
  Buffers& b = *buffers_;
  const int w = image.width, h = image.height;

  // 1. The rendered sRGB frame to linear light.
  b.linear.create(h, w, CV_32FC3);
  const std::array<float, 256>& lin = linear_of_srgb_code();
  parallel_rows(h, [&](int v) {
    const std::uint8_t* in = image.data.data() + static_cast<std::size_t>(v) * w * 3;
    float* out = b.linear.ptr<float>(v);
    for (int i = 0; i < 3 * w; ++i) out[i] = lin[in[i]];
  });

  // 2. Optics: Gaussian point-spread function.
  if (c.blur && c.blur_sigma_px > 0)
    cv::GaussianBlur(b.linear, b.linear, cv::Size(0, 0), c.blur_sigma_px, c.blur_sigma_px, cv::BORDER_REFLECT);

  // 3. Optics: vignetting, 1 - s (1 - cos^4 theta), theta = atan(r / f) from the image centre.
  const bool vignette = c.vignetting && c.vignetting_strength > 0 && focal_px > 0;
  if (vignette && (b.vignette_w != w || b.vignette_h != h || b.vignette_focal != focal_px ||
                   b.vignette_strength != c.vignetting_strength)) {
    b.vignette.create(h, w, CV_32FC1);
    const double cx = (w - 1) / 2.0, cy = (h - 1) / 2.0, f2 = focal_px * focal_px;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const double t = 1.0 + ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / f2;  // 1 / cos^2
        b.vignette.at<float>(v, u) = static_cast<float>(1.0 - c.vignetting_strength * (1.0 - 1.0 / (t * t)));
      }
    b.vignette_w = w, b.vignette_h = h, b.vignette_focal = focal_px, b.vignette_strength = c.vignetting_strength;
  }

  // 4-6. Exposure and gain, the colour filter array, Poisson-Gaussian noise in linear light,
  // saturation at full scale and the ADC's quantisation; metering for the auto exposure.
  const bool mosaic = c.bayer;
  b.raw.create(h, w, mosaic ? CV_16UC1 : CV_16UC3);
  b.row_luminance.assign(h, 0.0);
  // Variance in full-scale units: shot  s / (full_well / gain), read  (read_e gain / full_well)^2.
  const float shot = static_cast<float>(c.analog_gain / c.full_well_e);
  const float read_var = static_cast<float>(std::pow(c.read_noise_e * c.analog_gain / c.full_well_e, 2));
  const bool noise = c.noise;
  const int levels = (1 << c.adc_bits) - 1;
  ExposeParams ep;
  ep.key = detail::counter_key(detail::splitmix64_mix(seed_ ^ 0x70686f746f6d6574ULL), static_cast<std::uint64_t>(frame));
  ep.normals = detail::normal_table().data();
  ep.scale = static_cast<float>(exposure_ * c.analog_gain);
  ep.to_levels = static_cast<float>(levels), ep.to_raw = static_cast<float>(kRawMax) / levels;
  ep.pattern = c.pattern;
  const double top = max_response(c);
  for (int i = 0; i < 3; ++i) ep.response[i] = static_cast<float>(c.channel_response[i] / top);
  ep.w = w;
  // Noise standard deviation tabulated over the signal (4096 steps of full scale, L1-resident): no
  // square root per sample; the variance is within 2 % of the law from 1 % of full scale up.
  if (noise)
    for (int i = 0; i <= kSigmaSteps; ++i) b.sigma[i] = std::sqrt(shot * static_cast<float>(i) / kSigmaSteps + read_var);
  ep.sigma = b.sigma.data();
  // One loop per combination of switches, chosen once per frame.
  using RowFunction = float (*)(const ExposeParams&, int, const float*, const float*, std::uint16_t*);
  static constexpr RowFunction kRows[8] = {
      &expose_row<false, false, false>, &expose_row<false, false, true>, &expose_row<false, true, false>,
      &expose_row<false, true, true>,   &expose_row<true, false, false>,  &expose_row<true, false, true>,
      &expose_row<true, true, false>,   &expose_row<true, true, true>};
  const RowFunction row = kRows[(mosaic ? 4 : 0) + (noise ? 2 : 0) + (c.quantise_raw ? 1 : 0)];
  parallel_rows(h, [&](int v) {
    b.row_luminance[v] = row(ep, v, b.linear.ptr<float>(v), vignette ? b.vignette.ptr<float>(v) : nullptr,
                             b.raw.ptr<std::uint16_t>(v));
  });

  // 7. Demosaicing of the raw mosaic.
  const cv::Mat* rgb = &b.raw;
  if (mosaic) {
    cv::demosaicing(b.raw, b.rgb16, demosaic_code(c.pattern, c.demosaic));
    rgb = &b.rgb16;
  }

  // 8-9. White balance, sRGB encoding and 8-bit quantisation, one table per channel.
  parallel_rows(h, [&](int v) {
    const std::uint16_t* in = rgb->ptr<std::uint16_t>(v);
    std::uint8_t* out = image.data.data() + static_cast<std::size_t>(v) * w * 3;
    for (int u = 0; u < w; ++u) {
      out[3 * u] = encode_lut_[0][in[3 * u]];
      out[3 * u + 1] = encode_lut_[1][in[3 * u + 1]];
      out[3 * u + 2] = encode_lut_[2][in[3 * u + 2]];
    }
  });

  // 10. Transport: JPEG compression and decompression (libjpeg-turbo, as a UVC webcam's MJPEG). The frame is coded as two
  // horizontal strips split on a 16-row MCU boundary, in parallel: the same 8x8 DCT blocks and
  // quantisation as one image; only the chroma upsampling of the two rows at the seam differs.
  if (c.jpeg) {
    const int strips = h >= 64 ? 2 : 1;
    std::array<int, 3> edge{0, strips == 2 ? (h / 2) / 16 * 16 : h, h};
    const auto code = [&](int s) {
      std::uint8_t* strip = image.data.data() + static_cast<std::size_t>(edge[s]) * w * 3;
      const int rows = edge[s + 1] - edge[s];
      b.jpeg[s] = perception::encode_jpeg(strip, w, rows, 3, c.jpeg_quality);
      const perception::DecodedImage decoded = perception::decode_image(b.jpeg[s].data(), b.jpeg[s].size(), "photometric model JPEG");
      if (decoded.height != rows || decoded.width != w || decoded.channels != 3) throw std::runtime_error("photometric model: JPEG round trip failed");
      std::copy(decoded.samples8.begin(), decoded.samples8.end(), strip);
    };
    if (strips == 2) {
      std::exception_ptr failure;
      std::thread other([&] {
        try {
          code(1);
        } catch (...) {
          failure = std::current_exception();
        }
      });
      code(0);
      other.join();
      if (failure) std::rethrow_exception(failure);
    } else {
      code(0);
    }
  }

  // Auto exposure: the next frame's exposure from this frame's mean luminance (rows summed in order,
  // so the figure does not depend on the thread split), damped and limited.
  const double mean = std::accumulate(b.row_luminance.begin(), b.row_luminance.end(), 0.0) / (static_cast<double>(w) * h);
  last_mean_luminance_ = mean;
  if (c.auto_exposure) {
    const double ratio = mean > 1e-6 ? c.ae_target / mean : 1e6;
    exposure_ = std::clamp(exposure_ * std::pow(ratio, c.ae_speed), c.exposure_min, c.exposure_max);
  }
}

void PhotometricCamera::settle_exposure(const perception::ColourImage& scene, int frames) {
  const PhotometricConfig& c = config_;
  if (!c.enabled || !c.auto_exposure || frames <= 0 || scene.empty()) return;
  // Linear luminance (Rec. 709 weights) of every pixel, once; then the loop of apply() on its mean.
  const std::array<float, 256>& linear = linear_of_srgb_code();
  std::vector<float> y(static_cast<std::size_t>(scene.width) * scene.height);
  for (std::size_t k = 0; k < y.size(); ++k) {
    const std::uint8_t* p = &scene.data[3 * k];
    y[k] = 0.2126f * linear[p[0]] + 0.7152f * linear[p[1]] + 0.0722f * linear[p[2]];
  }
  for (int f = 0; f < frames; ++f) {
    const float scale = static_cast<float>(exposure_ * c.analog_gain);
    double sum = 0;
    for (float v : y) sum += std::min(1.0f, v * scale);
    const double mean = sum / static_cast<double>(y.size());
    const double ratio = mean > 1e-6 ? c.ae_target / mean : 1e6;
    exposure_ = std::clamp(exposure_ * std::pow(ratio, c.ae_speed), c.exposure_min, c.exposure_max);
  }
}

NoiseCurve::NoiseCurve(int bins, int block, double max_slope, double quantile, int clip_low, int clip_high)
    : bins_(bins), block_(block), max_slope_(max_slope), quantile_(quantile), clip_low_(clip_low), clip_high_(clip_high),
      stds_(static_cast<std::size_t>(bins)) {
  if (bins < 1 || bins > 256 || block < 3 || !(quantile >= 0 && quantile < 1) || clip_low < 0 || clip_low >= clip_high || clip_high > 255)
    throw std::invalid_argument("NoiseCurve: bins in 1..256, block >= 3, quantile in [0, 1), 0 <= clip_low < clip_high <= 255");
}

void NoiseCurve::add(const perception::ColourImage& img) {
  const int n = block_;
  double sxx = 0;  // sum of squared centred coordinates along one axis
  for (int k = 0; k < n; ++k) sxx += (k - (n - 1) / 2.0) * (k - (n - 1) / 2.0);
  sxx *= n;
  const double count = static_cast<double>(n) * n;
  for (int by = 0; by + n <= img.height; by += n)
    for (int bx = 0; bx + n <= img.width; bx += n)
      for (int ch = 0; ch < img.channels; ++ch) {
        double sum = 0, sum2 = 0, su = 0, sv = 0;
        bool clipped = false;
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x) {
            const int val = img.at(bx + x, by + y, ch);
            clipped |= val <= clip_low_ || val >= clip_high_;
            sum += val, sum2 += static_cast<double>(val) * val;
            su += (x - (n - 1) / 2.0) * val, sv += (y - (n - 1) / 2.0) * val;
          }
        if (clipped) continue;
        const double mean = sum / count, gu = su / sxx, gv = sv / sxx;
        if (std::hypot(gu, gv) > max_slope_) continue;
        // Residual of the plane fit: total sum of squares minus what the mean and slopes explain.
        const double ss = std::max(0.0, sum2 - count * mean * mean - gu * gu * sxx - gv * gv * sxx);
        const int bin = std::min(bins_ - 1, static_cast<int>(mean * bins_ / 256.0));
        stds_[bin].push_back(static_cast<float>(std::sqrt(ss / (count - 3))));
      }
}

std::vector<NoiseCurveBin> NoiseCurve::bins() const {
  std::vector<NoiseCurveBin> out(static_cast<std::size_t>(bins_));
  for (int i = 0; i < bins_; ++i) {
    NoiseCurveBin& b = out[i];
    b.lo = 256.0 * i / bins_, b.hi = 256.0 * (i + 1) / bins_;
    std::vector<float> s = stds_[i];
    b.blocks = static_cast<std::int64_t>(s.size());
    if (s.empty()) continue;
    const std::size_t k = static_cast<std::size_t>(quantile_ * static_cast<double>(s.size()));
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(k), s.end());
    b.median_std = s[k];
  }
  return out;
}

}  // namespace twinrig::sim
