#include "twinrig/perception/gesture.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "twinrig/perception/opencv_image.hpp"

namespace twinrig::perception {

Hsi rgb_to_hsi(double r, double g, double b) {
  Hsi out;
  const double sum = r + g + b;
  out.i = sum / 3.0;
  out.s = sum > 0 ? 1.0 - 3.0 * std::min({r, g, b}) / sum : 0.0;
  const double num = 0.5 * ((r - g) + (r - b));
  const double den = std::sqrt((r - g) * (r - g) + (r - b) * (g - b));
  if (den <= 1e-12) return out;  // achromatic: hue undefined, reported as 0
  const double c = std::clamp(num / den, -1.0, 1.0);
  double h = std::acos(c) * 180.0 / std::numbers::pi;
  if (b > g) h = 360.0 - h;
  out.h_deg = h >= 360.0 ? h - 360.0 : h;
  return out;
}

double skin_hue_fraction(double h_deg) {
  double f = std::fmod(h_deg + 180.0, 360.0);
  if (f < 0) f += 360.0;
  return f / 360.0;
}

void validate(const GestureParams& p) {
  const auto fail = [](const std::string& what) { throw std::invalid_argument("GestureParams: " + what); };
  if (!(p.hue_min >= 0 && p.hue_min < p.hue_max && p.hue_max <= 1)) fail("need 0 <= hue_min < hue_max <= 1");
  if (!(p.hue_offset_deg >= -360 && p.hue_offset_deg <= 360)) fail("hue_offset_deg must be in [-360, 360]");
  if (!(p.saturation_min >= 0 && p.saturation_min < p.saturation_max && p.saturation_max <= 1))
    fail("need 0 <= saturation_min < saturation_max <= 1");
  if (!(p.intensity_min >= 0 && p.intensity_min < 1)) fail("intensity_min must be in [0, 1)");
  if (!(p.dark_intensity >= 0 && p.dark_intensity < 1)) fail("dark_intensity must be in [0, 1)");
  if (p.working_size < 0 || p.working_size > 100000) fail("working_size must be in [0, 100000] px (0 = full resolution)");
  if (!(p.smoothing_sigma >= 0 && p.smoothing_sigma <= 0.05)) fail("smoothing_sigma must be in [0, 0.05] (of the image's shorter side)");
  if (!(p.skin_gate > 0 && p.skin_gate <= 1000)) fail("skin_gate must be in (0, 1000]");
  if (p.adapt_iterations < 1 || p.adapt_iterations > 10) fail("adapt_iterations must be in [1, 10]");
  if (!(p.border_ring > 0 && p.border_ring <= 0.25)) fail("border_ring must be in (0, 0.25] (of the image's shorter side)");
  if (!(p.min_hand_area > 0 && p.min_hand_area < 1)) fail("min_hand_area must be in (0, 1) (of the image's area)");
  if (!(p.split_min_tip >= 0 && p.split_min_tip <= 10)) fail("split_min_tip must be in [0, 10]");
  if (!(p.structuring_factor > 0 && p.structuring_factor <= 8)) fail("structuring_factor must be in (0, 8]");
  if (!(p.dilation_factor >= 0.5 && p.dilation_factor <= 3)) fail("dilation_factor must be in [0.5, 3]");
  if (!(p.finger_min_area >= 0 && p.finger_min_area <= 100)) fail("finger_min_area must be in [0, 100]");
  if (!(p.finger_min_reach >= 0 && p.finger_min_reach <= 20)) fail("finger_min_reach must be in [0, 20]");
  if (!(p.finger_min_protrusion >= 0 && p.finger_min_protrusion <= 20)) fail("finger_min_protrusion must be in [0, 20]");
  if (!(p.wrist_side_deg >= 0 && p.wrist_side_deg <= 180)) fail("wrist_side_deg must be in [0, 180]");
}

namespace {

void require_rgb(const ColourImage& rgb, const char* who) {
  if (rgb.channels != 3 || rgb.data.size() != static_cast<std::size_t>(rgb.width) * rgb.height * 3)
    throw std::invalid_argument(std::string(who) + ": expected an 8-bit RGB image");
}

// An RGB image and, when given, a background frame of the same size.
void require_rgb_and_background(const ColourImage& rgb, const ColourImage* background, const char* who) {
  require_rgb(rgb, who);
  if (!background) return;
  require_rgb(*background, who);
  if (background->width != rgb.width || background->height != rgb.height)
    throw std::invalid_argument(std::string(who) + ": the background frame is " + std::to_string(background->width) + "x" +
                                std::to_string(background->height) + ", the image " + std::to_string(rgb.width) + "x" +
                                std::to_string(rgb.height));
}

// Full-frame buffers reused from call to call on a thread: a fresh allocation of a frame-sized buffer is
// served by new pages, and faulting them in cost more than the arithmetic on them.
struct Scratch {
  std::vector<std::uint8_t> smoothed, background_smoothed;
  std::vector<float> features[6];  // the image's planes a, b, l, then the background frame's
  cv::Mat binary, labels, stats, centroids, region_mask, gaps, region_labels;
  SkinSegmentation segmentation;  // count_fingers' masks
  ColourImage reduced, reduced_background;
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// The image smoothed by the Gaussian of `smoothing_sigma` (relative to the shorter side), or the image itself.
const std::uint8_t* smoothed_pixels(const ColourImage& rgb, const GestureParams& p, std::vector<std::uint8_t>& buffer) {
  const double sigma = p.smoothing_sigma * std::min(rgb.width, rgb.height);
  if (sigma < 0.3 || rgb.data.empty()) return rgb.data.data();  // a kernel under a third of a pixel is the identity
  buffer.resize(rgb.data.size());
  cv::Mat out(rgb.height, rgb.width, CV_8UC3, buffer.data());
  cv::GaussianBlur(mat_view(rgb), out, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
  return buffer.data();
}

// `image` as a zeroed one-channel image of that size, its buffer reused.
void reset(Image<std::uint8_t>& image, int width, int height) {
  image.width = width, image.height = height, image.channels = 1;
  image.data.assign(static_cast<std::size_t>(width) * height, 0);
}

// Eq. 9 on every RGB pixel, into `mask`.
void hsi_test(const std::uint8_t* px, int width, int height, const GestureParams& p, Image<std::uint8_t>& mask) {
  reset(mask, width, height);
  // Eq. 9 on eq. 8, with the hue interval of the shifted scale turned back into degrees of eq. 8.
  const double lo_deg = p.hue_min * 360.0 - p.hue_offset_deg, hi_deg = p.hue_max * 360.0 - p.hue_offset_deg;
  const float i_min = static_cast<float>(3.0 * 255.0 * p.intensity_min);
  const float i_dark = static_cast<float>(3.0 * 255.0 * p.dark_intensity);
  const float s_min = static_cast<float>(p.saturation_min), s_max = static_cast<float>(p.saturation_max);
  // The hue's 60-degree sector follows from the order of R, G, B: sectors outside (lo, hi) need no
  // acos, sectors wholly inside it neither. 0: R >= G >= B [0, 60], 1: G > R >= B, 2: G >= B > R,
  // 3: B > G >= R, 4: B >= R > G, 5: R > B > G [300, 360].
  const auto in_interval = [&](double deg) {
    double d = deg - lo_deg;
    d -= 360.0 * std::floor(d / 360.0);
    return d > 0.0 && d < hi_deg - lo_deg;
  };
  std::array<int, 6> sector{};  // 0 outside, 1 partly inside (an end of the interval in it), 2 wholly inside
  const auto wrap360 = [](double deg) { return deg - 360.0 * std::floor(deg / 360.0); };
  for (int q = 0; q < 6; ++q) {
    const auto in_sector = [&](double deg) { return wrap360(deg) >= 60.0 * q && wrap360(deg) <= 60.0 * (q + 1); };
    const bool end_inside = in_sector(lo_deg) || in_sector(hi_deg) || (q == 5 && (wrap360(lo_deg) == 0 || wrap360(hi_deg) == 0));
    sector[q] = end_inside ? 1 : in_interval(60.0 * q + 30.0) ? 2 : 0;
  }
  const std::size_t n = static_cast<std::size_t>(width) * height;
  for (std::size_t k = 0; k < n; ++k, px += 3) {
    const float r = px[0], g = px[1], b = px[2];
    const float sum = r + g + b;
    if (sum <= i_min || sum <= 0.0f) continue;
    const float s = 1.0f - 3.0f * std::min({r, g, b}) / sum;
    if (!(s > s_min && (s < s_max || s_max >= 1.0f || sum < i_dark))) continue;  // s_max = 1: no upper bound
    const int q = r >= g ? (g >= b ? 0 : (r > b ? 5 : 4)) : (r >= b ? 1 : (g >= b ? 2 : 3));
    if (sector[q] == 0) continue;
    if (sector[q] == 2) {
      mask.data[k] = 255;
      continue;
    }
    const float num = 0.5f * ((r - g) + (r - b));
    const float den = std::sqrt((r - g) * (r - g) + (r - b) * (g - b));
    if (den <= 0.0f) continue;
    float h = std::acos(std::clamp(num / den, -1.0f, 1.0f)) * (180.0f / std::numbers::pi_v<float>);
    if (b > g) h = 360.0f - h;
    if (in_interval(h)) mask.data[k] = 255;
  }
}

// Colour features of the adaptive skin test: log-chromaticity ln(R/G), ln(B/G) and log-intensity, each
// channel offset by a few levels so that the noise of dark pixels does not blow up the logarithms. Kept
// in three planes so that the per-pixel tests below vectorise.
struct ColourFeatures {
  float *a, *b, *l;

  // Planes in `planes` (three buffers, resized to n).
  ColourFeatures(const std::uint8_t* px, std::size_t n, std::vector<float>* planes) {
    for (int i = 0; i < 3; ++i) planes[i].resize(n);
    a = planes[0].data(), b = planes[1].data(), l = planes[2].data();
    static const auto tables = [] {
      std::pair<std::array<float, 256>, std::array<float, 766>> t;
      for (int i = 0; i < 256; ++i) t.first[i] = std::log(i + 4.0f);
      for (int i = 0; i < 766; ++i) t.second[i] = std::log(i + 12.0f);
      return t;
    }();
    const auto& [channel, sum] = tables;
    for (std::size_t k = 0; k < n; ++k, px += 3) {
      a[k] = channel[px[0]] - channel[px[1]];
      b[k] = channel[px[2]] - channel[px[1]];
      l[k] = sum[px[0] + px[1] + px[2]];
    }
  }
  static float intensity(double sum_of_channels) { return std::log(static_cast<float>(sum_of_channels) + 12.0f); }
};

// A Gaussian fitted to colour features: accumulate, fit, then squared Mahalanobis distances.
class ColourGaussian {
 public:
  void add(float a, float b, float l) {
    const Eigen::Vector3d d(a, b, l);
    sum_ += d, outer_ += d * d.transpose(), ++n_;
  }
  // Fits mean and covariance; a variance floor keeps a flat wall's Gaussian from collapsing to a point.
  bool fit() {
    if (n_ < 10) return false;
    const Eigen::Vector3d mean = sum_ / static_cast<double>(n_);
    Eigen::Matrix3d cov = outer_ / static_cast<double>(n_) - mean * mean.transpose();
    cov.diagonal() += Eigen::Vector3d(kChromaFloor * kChromaFloor, kChromaFloor * kChromaFloor, kIntensityFloor * kIntensityFloor);
    const double det = cov.determinant();
    if (!(det > 0)) return false;
    const Eigen::Matrix3d inv = cov.inverse();
    m0_ = static_cast<float>(mean[0]), m1_ = static_cast<float>(mean[1]), m2_ = static_cast<float>(mean[2]);
    i00_ = static_cast<float>(inv(0, 0)), i11_ = static_cast<float>(inv(1, 1)), i22_ = static_cast<float>(inv(2, 2));
    i01_ = static_cast<float>(2 * inv(0, 1)), i02_ = static_cast<float>(2 * inv(0, 2)), i12_ = static_cast<float>(2 * inv(1, 2));
    log_det_ = static_cast<float>(std::log(det));
    return true;
  }
  float distance2(float a, float b, float l) const {
    const float x = a - m0_, y = b - m1_, z = l - m2_;
    return i00_ * x * x + i11_ * y * y + i22_ * z * z + i01_ * x * y + i02_ * x * z + i12_ * y * z;
  }
  float log_det() const { return log_det_; }

 private:
  static constexpr double kChromaFloor = 0.03, kIntensityFloor = 0.05;
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer_ = Eigen::Matrix3d::Zero();
  long long n_ = 0;
  float m0_ = 0, m1_ = 0, m2_ = 0, i00_ = 1, i11_ = 1, i22_ = 1, i01_ = 0, i02_ = 0, i12_ = 0, log_det_ = 0;
};

int min_hand_area_px(const GestureParams& p, int width, int height) {
  return std::max(1, static_cast<int>(std::ceil(p.min_hand_area * width * height)));
}

// The largest 8-connected component of at least `min_area` pixels (its label), or -1.
int largest_component(const cv::Mat& binary, int min_area, cv::Mat& labels, cv::Mat& stats, int* components = nullptr) {
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, scratch().centroids, 8, CV_32S);
  if (components) *components = n - 1;
  int best = -1;
  for (int c = 1; c < n; ++c) {
    const int area = stats.at<int>(c, cv::CC_STAT_AREA);
    if (area >= min_area && (best < 0 || area > stats.at<int>(best, cv::CC_STAT_AREA))) best = c;
  }
  return best;
}

// The skin test refined from the image (GestureParams::adapt_skin): returns false, leaving `mask` as
// it is, when the seed has no hand or the statistics cannot be fitted.
bool adapt_skin_mask(const std::uint8_t* px, const std::uint8_t* background, int w, int h, const GestureParams& p,
                     Image<std::uint8_t>& mask, Image<std::uint8_t>& foreground) {
  const std::size_t n = static_cast<std::size_t>(w) * h;
  Scratch& buffers = scratch();
  const ColourFeatures f(px, n, buffers.features);
  std::optional<ColourFeatures> empty_scene;
  if (background) empty_scene.emplace(background, n, buffers.features + 3);
  // The background's colours: those of the image's border ring outside the seed. With a background
  // frame, also the ring's change from that frame (exposure and white balance drift, sensor noise), so
  // that every pixel is compared with the empty scene at its own place to tell what is foreground.
  ColourGaussian wall, change;
  const int ring = std::max(1, static_cast<int>(std::lround(p.border_ring * std::min(w, h))));
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      if (u >= ring && u < w - ring && v >= ring && v < h - ring) u = w - ring;  // skip to the right-hand ring
      const std::size_t k = static_cast<std::size_t>(v) * w + u;
      if (mask.data[k]) continue;
      wall.add(f.a[k], f.b[k], f.l[k]);
      if (empty_scene) change.add(f.a[k] - empty_scene->a[k], f.b[k] - empty_scene->b[k], f.l[k] - empty_scene->l[k]);
    }
  if (background && !change.fit()) return false;
  if (!wall.fit()) return false;
  const int min_area = min_hand_area_px(p, w, h);
  const float l_min = ColourFeatures::intensity(3.0 * 255.0 * p.intensity_min);
  const float gate = static_cast<float>(p.skin_gate);
  reset(foreground, w, h);
  for (int it = 0; it < p.adapt_iterations; ++it) {
    cv::Mat& labels = buffers.labels;
    cv::Mat& stats = buffers.stats;
    const int hand = largest_component(mat_view(mask), min_area, labels, stats);
    if (hand < 0) return it > 0;
    ColourGaussian skin;
    const int x0 = stats.at<int>(hand, cv::CC_STAT_LEFT), y0 = stats.at<int>(hand, cv::CC_STAT_TOP);
    for (int v = y0; v < y0 + stats.at<int>(hand, cv::CC_STAT_HEIGHT); ++v) {
      const int* row = labels.ptr<int>(v);
      for (int u = x0; u < x0 + stats.at<int>(hand, cv::CC_STAT_WIDTH); ++u)
        if (row[u] == hand) {
          const std::size_t k = static_cast<std::size_t>(v) * w + u;
          skin.add(f.a[k], f.b[k], f.l[k]);
        }
    }
    if (!skin.fit()) return it > 0;
    // Quadratic discriminant between skin and background, gated to the skin's own spread. Foreground is
    // what is outside the background's gate: unlike the wall's colours or, with a background frame,
    // changed from the empty scene at that pixel.
    const float bias = skin.log_det() - wall.log_det();
    std::uint8_t* out = mask.data.data();
    std::uint8_t* fg = foreground.data.data();
    for (std::size_t k = 0; k < n; ++k) {
      const float ds = skin.distance2(f.a[k], f.b[k], f.l[k]), dw = wall.distance2(f.a[k], f.b[k], f.l[k]);
      const bool is_skin = (ds <= gate) & (f.l[k] > l_min) & (ds + bias < dw);
      out[k] = is_skin ? 255 : 0;
      fg[k] = (is_skin | (dw > gate)) ? 255 : 0;
    }
    if (empty_scene)
      for (std::size_t k = 0; k < n; ++k) {
        const float dc = change.distance2(f.a[k] - empty_scene->a[k], f.b[k] - empty_scene->b[k], f.l[k] - empty_scene->l[k]);
        fg[k] = (out[k] | (dc > gate)) ? 255 : 0;
      }
  }
  return true;
}

// Where the arm leaves the image: the longest run of border pixels labelled `which` along the image's
// perimeter (cyclic, so a run may turn a corner), its mean position; `length` is the run's length (0: none).
// A finger cut by the border makes a short run, the forearm or its sleeve the longest.
Eigen::Vector2d arm_exit(const cv::Mat& labels, int which, long long& length) {
  const int w = labels.cols, h = labels.rows;
  std::vector<cv::Point> perimeter;
  perimeter.reserve(2 * (w + h));
  for (int u = 0; u < w; ++u) perimeter.emplace_back(u, 0);
  for (int v = 1; v < h; ++v) perimeter.emplace_back(w - 1, v);
  for (int u = w - 2; u >= 0 && h > 1; --u) perimeter.emplace_back(u, h - 1);
  for (int v = h - 2; v >= 1 && w > 1; --v) perimeter.emplace_back(0, v);
  const int n = static_cast<int>(perimeter.size());
  std::vector<char> in(n);
  int first_out = -1;
  for (int i = 0; i < n; ++i) {
    in[i] = labels.at<int>(perimeter[i]) == which;
    if (!in[i] && first_out < 0) first_out = i;
  }
  length = 0;
  if (first_out < 0) {  // the whole border: no single exit
    length = n;
    return {0.5 * (w - 1), 0.5 * (h - 1)};
  }
  // Runs, starting after a pixel outside so that no run is split by the start.
  int best_start = 0, best_len = 0;
  for (int k = 1, run = 0, start = 0; k <= n; ++k) {
    const int i = (first_out + k) % n;
    if (in[i]) {
      if (run++ == 0) start = i;
      if (run > best_len) best_len = run, best_start = start;
    } else {
      run = 0;
    }
  }
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int k = 0; k < best_len; ++k) sum += Eigen::Vector2d(perimeter[(best_start + k) % n].x, perimeter[(best_start + k) % n].y);
  length = best_len;
  return best_len ? Eigen::Vector2d(sum / best_len) : Eigen::Vector2d(0, 0);
}

constexpr int kArmGridCells = 120;  // cells across the shorter side when finding where the arm leaves the image
constexpr double kSleeveGapFingerWidths = 0.5;  // foreground gaps closed when finding the arm, in finger widths W / 4

// The tips of component `c` of F_R: the most pieces it falls into when cut at distances from R_p2
// growing in steps of a quarter finger width, counting the pieces that reach `min_tip` finger widths
// beyond the cut with an area of at least min_tip / 2 (W / 4)^2 (GestureParams::split_min_tip).
int count_tips(const cv::Mat& labels, int c, const cv::Mat& stats, const cv::Mat& dist_core, double rho_dilate, double finger_width,
               double min_tip) {
  const cv::Rect box(stats.at<int>(c, cv::CC_STAT_LEFT), stats.at<int>(c, cv::CC_STAT_TOP), stats.at<int>(c, cv::CC_STAT_WIDTH),
                     stats.at<int>(c, cv::CC_STAT_HEIGHT));
  cv::Mat beyond(box.size(), CV_32F, cv::Scalar(-1));  // distance beyond R_p2, -1 outside the component
  float top = 0;
  for (int y = 0; y < box.height; ++y)
    for (int x = 0; x < box.width; ++x)
      if (labels.at<int>(y + box.y, x + box.x) == c) {
        const float e = std::max(0.0f, static_cast<float>(dist_core.at<float>(y + box.y, x + box.x) - rho_dilate));
        beyond.at<float>(y, x) = e;
        top = std::max(top, e);
      }
  const double tip = min_tip * finger_width, step = 0.25 * finger_width, min_piece = 0.5 * min_tip * finger_width * finger_width;
  int best = 1;
  cv::Mat cut, piece_labels, piece_stats, piece_centroids;
  for (double level = step; level + tip <= top; level += step) {
    cv::compare(beyond, level, cut, cv::CMP_GT);
    const int pieces = cv::connectedComponentsWithStats(cut, piece_labels, piece_stats, piece_centroids, 8, CV_32S);
    std::vector<float> reach(pieces, 0.0f);
    for (int y = 0; y < box.height; ++y)
      for (int x = 0; x < box.width; ++x)
        if (const int l = piece_labels.at<int>(y, x)) reach[l] = std::max(reach[l], beyond.at<float>(y, x));
    int tips = 0;
    for (int l = 1; l < pieces; ++l)
      if (reach[l] - level >= tip && piece_stats.at<int>(l, cv::CC_STAT_AREA) >= min_piece) ++tips;
    best = std::max(best, tips);
  }
  return best;
}

}  // namespace

Image<std::uint8_t> hsi_skin_mask(const ColourImage& rgb, const GestureParams& p) {
  require_rgb(rgb, "hsi_skin_mask");
  validate(p);
  Image<std::uint8_t> mask;
  hsi_test(smoothed_pixels(rgb, p, scratch().smoothed), rgb.width, rgb.height, p, mask);
  return mask;
}

namespace {

// segment_skin() into `out`, its buffers reused.
void segment_skin_into(const ColourImage& rgb, const GestureParams& p, const ColourImage* background, SkinSegmentation& out) {
  require_rgb_and_background(rgb, background, "segment_skin");
  validate(p);
  Scratch& buffers = scratch();
  const std::uint8_t* px = smoothed_pixels(rgb, p, buffers.smoothed);
  hsi_test(px, rgb.width, rgb.height, p, out.skin);
  out.adapted = p.adapt_skin && !rgb.data.empty() &&
                adapt_skin_mask(px, background ? smoothed_pixels(*background, p, buffers.background_smoothed) : nullptr, rgb.width,
                                rgb.height, p, out.skin, out.foreground);
}

}  // namespace

SkinSegmentation segment_skin(const ColourImage& rgb, const GestureParams& p, const ColourImage* background) {
  SkinSegmentation out;
  segment_skin_into(rgb, p, background, out);
  if (!out.adapted) out.foreground = {};
  return out;
}

Image<std::uint8_t> skin_mask(const ColourImage& rgb, const GestureParams& p, const ColourImage* background) {
  return segment_skin(rgb, p, background).skin;
}

GestureResult count_fingers_in_mask(const Image<std::uint8_t>& mask, const GestureParams& p, const Image<std::uint8_t>* foreground) {
  if (mask.channels != 1 || mask.data.size() != static_cast<std::size_t>(mask.width) * mask.height)
    throw std::invalid_argument("count_fingers_in_mask: expected a one-channel mask");
  if (foreground && (foreground->channels != 1 || foreground->width != mask.width || foreground->height != mask.height ||
                     foreground->data.size() != mask.data.size()))
    throw std::invalid_argument("count_fingers_in_mask: the foreground mask must be one channel of the mask's size");
  validate(p);
  GestureResult res;
  const int w = mask.width, h = mask.height;
  if (w == 0 || h == 0) return res;
  Scratch& buffers = scratch();
  cv::Mat& binary = buffers.binary;
  cv::compare(mat_view(mask), 0, binary, cv::CMP_GT);

  // Area filter (eq. 10): the area of every 8-connected skin component; the small ones are noise and
  // the hand is the largest of those left.
  cv::Mat& labels = buffers.labels;
  cv::Mat& stats = buffers.stats;
  const int hand = largest_component(binary, min_hand_area_px(p, w, h), labels, stats, &res.skin_components);
  res.rejected_components = res.skin_components - (hand >= 0 ? 1 : 0);
  if (p.keep_debug) res.skin_mask = image_of<std::uint8_t>(binary);
  if (hand < 0) return res;
  res.hand_found = true;

  // The hand's bounding box with a margin of one pixel that stays outside the hand: every step below
  // works in this window, and the image border counts as the hand's boundary.
  const int x0 = stats.at<int>(hand, cv::CC_STAT_LEFT), y0 = stats.at<int>(hand, cv::CC_STAT_TOP);
  const int bw = stats.at<int>(hand, cv::CC_STAT_WIDTH), bh = stats.at<int>(hand, cv::CC_STAT_HEIGHT);
  cv::Mat hand_mask = cv::Mat::zeros(bh + 2, bw + 2, CV_8UC1);
  {
    cv::Mat inner = hand_mask(cv::Rect(1, 1, bw, bh));
    cv::compare(labels(cv::Rect(x0, y0, bw, bh)), hand, inner, cv::CMP_EQ);
  }
  if (p.fill_holes) {
    // Pixels not reachable from outside the hand through non-hand pixels are holes.
    cv::Mat outside = hand_mask.clone();
    cv::floodFill(outside, cv::Point(0, 0), 255);
    hand_mask |= ~outside;
  }
  res.hand_area_px = cv::countNonZero(hand_mask);

  // Distance transform: its maximum is the palm centre, its value the palm radius r (sec. 4.3); the
  // centre is the mean of the pixels within half a pixel of the maximum near the arg-max (a ridge).
  cv::Mat dist;
  cv::distanceTransform(hand_mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  double r_max;
  cv::Point arg;
  cv::minMaxLoc(dist, nullptr, &r_max, nullptr, &arg);
  {
    double su = 0, sv = 0;
    long long cnt = 0;
    const double r2 = 0.25 * r_max * r_max;
    for (int y = 0; y < dist.rows; ++y) {
      const float* row = dist.ptr<float>(y);
      for (int x = 0; x < dist.cols; ++x)
        if (row[x] >= r_max - 0.5 && (x - arg.x) * (x - arg.x) + (y - arg.y) * (y - arg.y) <= r2) su += x, sv += y, ++cnt;
    }
    res.palm_centre_px = Eigen::Vector2d(su / cnt + x0 - 1, sv / cnt + y0 - 1);
  }
  res.palm_radius_px = r_max;
  res.hand_width_px = 2.0 * r_max;

  // Morphology (eq. 11, 12) with discs: the finger width is a quarter of the hand width (sec. 4.4) and S
  // is `structuring_factor` finger widths across. Erosion by a disc of radius rho keeps the pixels whose
  // distance to the background exceeds rho, dilation by rho' the pixels within rho' of R_p1: both are
  // read off distance transforms, exact Euclidean discs at any size.
  const double finger_width = res.hand_width_px / 4.0;
  res.structuring_diameter_px = p.structuring_factor * finger_width;
  const double rho_erode = 0.5 * res.structuring_diameter_px;
  const double rho_dilate = p.dilation_factor * rho_erode;
  cv::Mat not_palm_core;  // complement of R_p1 = I erode S
  cv::compare(dist, rho_erode, not_palm_core, cv::CMP_LE);
  cv::Mat dist_core;
  cv::distanceTransform(not_palm_core, dist_core, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  cv::Mat palm;  // R_p2 = R_p1 dilate S
  cv::compare(dist_core, rho_dilate, palm, cv::CMP_LE);
  if (cv::countNonZero(~not_palm_core) == 0) palm.setTo(0);  // nothing survived the erosion

  // F_R = I - R_p2 (eq. 13), and the finger rule on its components.
  cv::Mat fingers = hand_mask & ~palm;
  cv::Mat f_labels, f_stats, f_centroids;
  const int nf = cv::connectedComponentsWithStats(fingers, f_labels, f_stats, f_centroids, 8, CV_32S);
  res.candidates.resize(std::max(0, nf - 1));
  std::vector<double> reach2(res.candidates.size(), 0.0);
  std::vector<float> beyond(res.candidates.size(), 0.0f);  // farthest distance from R_p1, px
  const double cu = res.palm_centre_px.x() - x0 + 1, cv_ = res.palm_centre_px.y() - y0 + 1;
  for (int y = 0; y < f_labels.rows; ++y) {
    const int* row = f_labels.ptr<int>(y);
    for (int x = 0; x < f_labels.cols; ++x) {
      const int c = row[x];
      if (c == 0) continue;
      const double d2 = (x - cu) * (x - cu) + (y - cv_) * (y - cv_);
      reach2[c - 1] = std::max(reach2[c - 1], d2);
      beyond[c - 1] = std::max(beyond[c - 1], dist_core.at<float>(y, x));
      // Window pixel (x, y) is image pixel (x + x0 - 1, y + y0 - 1).
      const int u = x + x0 - 1, v = y + y0 - 1;
      if (u == 0 || v == 0 || u == w - 1 || v == h - 1) res.candidates[c - 1].touches_border = true;
    }
  }
  // The forearm's direction: from the palm centre to the mean of the border pixels where the arm leaves
  // the image: those of the foreground region that holds the hand (a sleeve is foreground, not skin), or,
  // without a foreground or when that region is not an arm (it lines more than a quarter of the border:
  // clutter, not a limb), those of the hand itself.
  {
    cv::Mat& region_labels = buffers.region_labels;
    int region = -1;
    // On a grid of about kArmGridCells cells across the image's shorter side (the arm is wide: no need
    // of every pixel), a cell being foreground when any pixel in it is.
    const int step = std::max(1, std::min(w, h) / kArmGridCells);
    if (foreground) {
      // The foreground with gaps narrower than half a finger width closed (a striped sleeve's light
      // stripes pass for the wall); the hand is part of it (skin is foreground).
      cv::Mat& region_mask = buffers.region_mask;
      cv::Mat& gaps = buffers.gaps;
      const cv::Size grid((w + step - 1) / step, (h + step - 1) / step);
      if (step > 1)
        cv::resize(mat_view(*foreground), region_mask, grid, 0, 0, cv::INTER_AREA);
      else
        mat_view(*foreground).copyTo(region_mask);
      cv::compare(region_mask, 0, region_mask, cv::CMP_EQ);
      cv::distanceTransform(region_mask, gaps, cv::DIST_L2, cv::DIST_MASK_3, CV_32F);
      cv::compare(gaps, kSleeveGapFingerWidths * 0.5 * r_max / step, region_mask, cv::CMP_LE);
      cv::connectedComponents(region_mask, region_labels, 8, CV_32S);
      const cv::Point cell(std::clamp(static_cast<int>(res.palm_centre_px.x()) / step, 0, grid.width - 1),
                           std::clamp(static_cast<int>(res.palm_centre_px.y()) / step, 0, grid.height - 1));
      region = region_labels.at<int>(cell);
      if (region <= 0) region = -1;
    }
    long long cnt = 0;
    Eigen::Vector2d exit = res.palm_centre_px;
    if (region > 0) {
      exit = (arm_exit(region_labels, region, cnt) + Eigen::Vector2d::Constant(0.5)) * step - Eigen::Vector2d::Constant(0.5);
      if (cnt > region_labels.cols + region_labels.rows) cnt = 0;  // lines half the border: clutter, not an arm
    }
    if (cnt == 0) exit = arm_exit(labels, hand, cnt);
    const Eigen::Vector2d d = exit - res.palm_centre_px;
    if (cnt && d.norm() > 1e-9) res.forearm_found = true, res.forearm_direction = d.normalized();
  }
  const double cos_wrist = std::cos(p.wrist_side_deg * std::numbers::pi / 180.0);
  const double min_area = p.finger_min_area * finger_width * finger_width;
  const double min_reach = p.finger_min_reach * r_max;
  for (int c = 1; c < nf; ++c) {
    FingerCandidate& f = res.candidates[c - 1];
    f.area_px = f_stats.at<int>(c, cv::CC_STAT_AREA);
    f.reach_px = std::sqrt(reach2[c - 1]);
    f.protrusion_px = std::max(0.0, beyond[c - 1] - rho_dilate);
    f.centroid_px = Eigen::Vector2d(f_centroids.at<double>(c, 0) + x0 - 1, f_centroids.at<double>(c, 1) + y0 - 1);
    const Eigen::Vector2d to_centroid = f.centroid_px - res.palm_centre_px;
    f.wrist_side = res.forearm_found && p.wrist_side_deg > 0 && to_centroid.norm() > 0 &&
                   to_centroid.normalized().dot(res.forearm_direction) > cos_wrist;
    f.counted = f.area_px >= min_area && f.reach_px >= min_reach && f.protrusion_px >= p.finger_min_protrusion * finger_width && !(p.ignore_border_components && f.touches_border) &&
                !f.wrist_side;
    if (f.counted) {
      if (p.split_min_tip > 0) f.tips = count_tips(f_labels, c, f_stats, dist_core, rho_dilate, finger_width, p.split_min_tip);
      res.fingers += f.tips;
    }
  }

  if (p.keep_debug) {
    // The window's masks back in full-image coordinates.
    const auto full = [&](const cv::Mat& window) {
      cv::Mat out = cv::Mat::zeros(h, w, CV_8UC1);
      window(cv::Rect(1, 1, bw, bh)).copyTo(out(cv::Rect(x0, y0, bw, bh)));
      return image_of<std::uint8_t>(out);
    };
    res.hand_mask = full(hand_mask);
    res.palm_mask = full(palm & hand_mask);
    res.finger_mask = full(fingers);
  }
  return res;
}

namespace {

// The factor count_fingers() reduces an image by (GestureParams::working_size).
int working_factor(int width, int height, int working_size) {
  if (working_size <= 0) return 1;
  const int shorter = std::min(width, height);
  return std::max(1, (shorter + working_size - 1) / working_size);
}

// `rgb` reduced by `factor` (area averaging) into `out`.
const ColourImage& reduce(const ColourImage& rgb, int factor, ColourImage& out) {
  out.width = std::max(1, rgb.width / factor), out.height = std::max(1, rgb.height / factor), out.channels = 3;
  out.data.resize(static_cast<std::size_t>(out.width) * out.height * 3);
  cv::Mat dst = mat_view(out);
  cv::resize(mat_view(rgb), dst, dst.size(), 0, 0, cv::INTER_AREA);
  return out;
}

// A result measured on the image reduced by (sx, sy) in the input image's pixels.
void scale_result(GestureResult& r, double sx, double sy, int width, int height) {
  const double s = std::sqrt(sx * sy);
  const auto point = [&](Eigen::Vector2d& q) { q = Eigen::Vector2d((q.x() + 0.5) * sx - 0.5, (q.y() + 0.5) * sy - 0.5); };
  point(r.palm_centre_px);
  r.palm_radius_px *= s, r.hand_width_px *= s, r.structuring_diameter_px *= s;
  r.hand_area_px = static_cast<int>(std::lround(r.hand_area_px * sx * sy));
  for (FingerCandidate& f : r.candidates) {
    f.area_px = static_cast<int>(std::lround(f.area_px * sx * sy));
    f.reach_px *= s, f.protrusion_px *= s;
    point(f.centroid_px);
  }
  for (Image<std::uint8_t>* m : {&r.skin_mask, &r.hand_mask, &r.palm_mask, &r.finger_mask}) {
    if (m->data.empty()) continue;
    cv::Mat full;
    cv::resize(mat_view(*m), full, cv::Size(width, height), 0, 0, cv::INTER_NEAREST);
    *m = image_of<std::uint8_t>(full);
  }
}

}  // namespace

GestureResult count_fingers(const ColourImage& rgb, const GestureParams& p, const ColourImage* background) {
  require_rgb_and_background(rgb, background, "count_fingers");
  validate(p);
  Scratch& buffers = scratch();
  const int factor = working_factor(rgb.width, rgb.height, p.working_size);
  const ColourImage& image = factor > 1 ? reduce(rgb, factor, buffers.reduced) : rgb;
  const ColourImage* empty_scene = background && factor > 1 ? &reduce(*background, factor, buffers.reduced_background) : background;
  SkinSegmentation& seg = buffers.segmentation;
  segment_skin_into(image, p, empty_scene, seg);
  GestureResult res = count_fingers_in_mask(seg.skin, p, seg.adapted ? &seg.foreground : nullptr);
  res.skin_adapted = seg.adapted;
  if (factor > 1)
    scale_result(res, static_cast<double>(rgb.width) / image.width, static_cast<double>(rgb.height) / image.height, rgb.width, rgb.height);
  return res;
}

}  // namespace twinrig::perception
