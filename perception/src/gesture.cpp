#include "twinrig/perception/gesture.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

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
  if (!(p.smoothing_sigma_px >= 0 && p.smoothing_sigma_px <= 20)) fail("smoothing_sigma_px must be in [0, 20]");
  if (p.closing_radius_px < 0 || p.closing_radius_px > 50) fail("closing_radius_px must be in [0, 50]");
  if (p.min_hand_area_px < 1) fail("min_hand_area_px must be >= 1");
  if (!(p.structuring_factor > 0 && p.structuring_factor <= 8)) fail("structuring_factor must be in (0, 8]");
  if (!(p.dilation_factor >= 0.5 && p.dilation_factor <= 3)) fail("dilation_factor must be in [0.5, 3]");
  if (!(p.finger_min_area >= 0 && p.finger_min_area <= 100)) fail("finger_min_area must be in [0, 100]");
  if (!(p.finger_min_reach >= 0 && p.finger_min_reach <= 20)) fail("finger_min_reach must be in [0, 20]");
  if (!(p.finger_min_protrusion >= 0 && p.finger_min_protrusion <= 20)) fail("finger_min_protrusion must be in [0, 20]");
  if (!(p.wrist_side_deg >= 0 && p.wrist_side_deg <= 180)) fail("wrist_side_deg must be in [0, 180]");
}

Image<std::uint8_t> skin_mask(const ColourImage& rgb, const GestureParams& p) {
  if (rgb.channels != 3 || rgb.data.size() != static_cast<std::size_t>(rgb.width) * rgb.height * 3)
    throw std::invalid_argument("skin_mask: expected an 8-bit RGB image");
  validate(p);
  Image<std::uint8_t> mask(rgb.width, rgb.height, 1, 0);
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
  const std::size_t n = static_cast<std::size_t>(rgb.width) * rgb.height;
  std::vector<std::uint8_t> smoothed;
  const std::uint8_t* px = rgb.data.data();
  if (p.smoothing_sigma_px > 0 && n > 0) {
    smoothed.resize(rgb.data.size());
    cv::Mat out(rgb.height, rgb.width, CV_8UC3, smoothed.data());
    cv::GaussianBlur(mat_view(rgb), out, cv::Size(0, 0), p.smoothing_sigma_px, p.smoothing_sigma_px, cv::BORDER_REFLECT);
    px = smoothed.data();
  }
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
  return mask;
}

GestureResult count_fingers_in_mask(const Image<std::uint8_t>& mask, const GestureParams& p) {
  if (mask.channels != 1 || mask.data.size() != static_cast<std::size_t>(mask.width) * mask.height)
    throw std::invalid_argument("count_fingers_in_mask: expected a one-channel mask");
  validate(p);
  GestureResult res;
  const int w = mask.width, h = mask.height;
  if (w == 0 || h == 0) return res;
  cv::Mat binary;
  cv::compare(mat_view(mask), 0, binary, cv::CMP_GT);
  if (p.closing_radius_px > 0) {
    const int d = 2 * p.closing_radius_px + 1;
    cv::morphologyEx(binary, binary, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d)),
                     cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  }

  // Area filter (eq. 10): the area of every 8-connected skin component; the small ones are noise and
  // the hand is the largest of those left.
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
  res.skin_components = n - 1;
  int hand = -1;
  for (int c = 1; c < n; ++c) {
    const int area = stats.at<int>(c, cv::CC_STAT_AREA);
    if (area >= p.min_hand_area_px && (hand < 0 || area > stats.at<int>(hand, cv::CC_STAT_AREA))) hand = c;
  }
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
  // The forearm's direction: from the palm centre to the mean of the hand's pixels on the image border.
  {
    double su = 0, sv = 0;
    long long cnt = 0;
    const auto visit = [&](int u, int v) {
      if (labels.at<int>(v, u) == hand) su += u, sv += v, ++cnt;
    };
    for (int u = 0; u < w; ++u) visit(u, 0), visit(u, h - 1);
    for (int v = 1; v + 1 < h; ++v) visit(0, v), visit(w - 1, v);
    const Eigen::Vector2d d = cnt ? Eigen::Vector2d(Eigen::Vector2d(su / cnt, sv / cnt) - res.palm_centre_px) : Eigen::Vector2d::Zero();
    if (d.norm() > 1e-9) res.forearm_found = true, res.forearm_direction = d.normalized();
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
    if (f.counted) ++res.fingers;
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

GestureResult count_fingers(const ColourImage& rgb, const GestureParams& p) {
  return count_fingers_in_mask(skin_mask(rgb, p), p);
}

}  // namespace twinrig::perception
