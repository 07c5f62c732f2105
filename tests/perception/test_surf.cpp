// Tests of the SURF detector / descriptor (perception/surf.hpp). The invariance tests follow the
// protocol of OpenCV's own detector and descriptor invariance tests (FACTS.md, sec. 4): a keypoint
// is repeated when the circles of radius size / 2 overlap with IoU >= 0.5 after the known transform.
// Every test image is generated here from a fixed seed; no image files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <time.h>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "twinrig/perception/surf.hpp"

// Named after the file: a unity build compiles it with the other tests of its program.
namespace surf_test {

using namespace twinrig::perception;

namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Test images

// Uniform double in [a, b) from the raw mt19937 output (the engine's sequence is fixed by the
// standard, unlike the distributions), so the images do not depend on the standard library's
// distribution algorithms.
struct Rng {
  std::mt19937 engine;
  explicit Rng(std::uint32_t seed) : engine(seed) {}
  double uniform(double a, double b) { return a + (b - a) * (static_cast<double>(engine()) / 4294967296.0); }
};

// A grey image rich in blobs: random filled circles, ellipses and rotated rectangles of random grey
// levels and sizes (radius ~3..35 px) on a mid-grey background, anti-aliased and lightly blurred.
cv::Mat make_textured_image(int width, int height, std::uint32_t seed, int shapes = 260) {
  Rng rng(seed);
  cv::Mat img(height, width, CV_8UC1, cv::Scalar(128));
  constexpr int kShift = 4;  // sub-pixel bits for the drawing functions
  constexpr double kOne = 1 << kShift;
  for (int n = 0; n < shapes; ++n) {
    const int kind = static_cast<int>(rng.uniform(0.0, 3.0));
    const double grey = rng.uniform(0.0, 255.0);
    const double cx = rng.uniform(-10.0, width + 10.0);
    const double cy = rng.uniform(-10.0, height + 10.0);
    // Smaller shapes are more frequent (roughly uniform in log radius).
    const double r = std::exp(rng.uniform(std::log(3.0), std::log(35.0)));
    const cv::Point c(static_cast<int>(cx * kOne), static_cast<int>(cy * kOne));
    if (kind == 0) {
      cv::circle(img, c, static_cast<int>(r * kOne), cv::Scalar(grey), cv::FILLED, cv::LINE_AA, kShift);
    } else if (kind == 1) {
      const double ratio = rng.uniform(0.4, 1.0);
      const double angle = rng.uniform(0.0, 180.0);
      cv::ellipse(img, c, cv::Size(static_cast<int>(r * kOne), static_cast<int>(r * ratio * kOne)), angle, 0.0,
                  360.0, cv::Scalar(grey), cv::FILLED, cv::LINE_AA, kShift);
    } else {
      const double ratio = rng.uniform(0.4, 1.0);
      const double angle = rng.uniform(0.0, kPi);
      const double ca = std::cos(angle), sa = std::sin(angle);
      const double hx = r, hy = r * ratio;
      std::vector<cv::Point> corners;
      for (int k = 0; k < 4; ++k) {
        const double ux = (k == 0 || k == 3) ? -hx : hx;
        const double uy = (k < 2) ? -hy : hy;
        corners.emplace_back(static_cast<int>((cx + ca * ux - sa * uy) * kOne),
                             static_cast<int>((cy + sa * ux + ca * uy) * kOne));
      }
      cv::fillConvexPoly(img, corners, cv::Scalar(grey), cv::LINE_AA, kShift);
    }
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.0);
  return img;
}

Image<std::uint8_t> to_image(const cv::Mat& m) {
  if (m.type() != CV_8UC1) throw std::invalid_argument("to_image: expected CV_8UC1");
  Image<std::uint8_t> img(m.cols, m.rows, 1);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) img.at(u, v) = m.at<std::uint8_t>(v, u);
  return img;
}

// A bright (amplitude > 0) or dark Gaussian blob of standard deviation sigma (px) at (cx, cy).
Image<std::uint8_t> gaussian_blob(int w, int h, double cx, double cy, double sigma, double background,
                                  double amplitude) {
  Image<std::uint8_t> img(w, h, 1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const double r2 = (u - cx) * (u - cx) + (v - cy) * (v - cy);
      const double g = background + amplitude * std::exp(-r2 / (2.0 * sigma * sigma));
      img.at(u, v) = static_cast<std::uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
  return img;
}

// ---------------------------------------------------------------------------------------------
// Keypoint geometry (the OpenCV invariance-test oracle, written afresh)

// A detector-neutral keypoint: position (px), diameter `size` (px), angle in degrees [0, 360)
// measured from +x towards +y.
struct Kp {
  double x, y, size, angle_deg;
};

// Area of the intersection of two discs.
double disc_intersection(double x0, double y0, double r0, double x1, double y1, double r1) {
  const double d = std::hypot(x1 - x0, y1 - y0);
  if (d >= r0 + r1) return 0.0;
  if (d + std::min(r0, r1) <= std::max(r0, r1)) return kPi * std::min(r0, r1) * std::min(r0, r1);
  const double a0 = std::acos(std::clamp((r0 * r0 + d * d - r1 * r1) / (2.0 * r0 * d), -1.0, 1.0));
  const double a1 = std::acos(std::clamp((r1 * r1 + d * d - r0 * r0) / (2.0 * r1 * d), -1.0, 1.0));
  return r0 * r0 * (a0 - 0.5 * std::sin(2.0 * a0)) + r1 * r1 * (a1 - 0.5 * std::sin(2.0 * a1));
}

// Intersection over union of the discs of radius size / 2 of two keypoints.
double circle_iou(double x0, double y0, double size0, double x1, double y1, double size1) {
  const double r0 = 0.5 * size0, r1 = 0.5 * size1;
  const double inter = disc_intersection(x0, y0, r0, x1, y1, r1);
  return inter / (kPi * (r0 * r0 + r1 * r1) - inter);
}

// Index of the keypoint in `set` whose circle overlaps (x, y, size) most, with that IoU.
std::pair<int, double> best_overlap(double x, double y, double size, const std::vector<Kp>& set) {
  int best = -1;
  double best_iou = 0.0;
  for (std::size_t i = 0; i < set.size(); ++i) {
    const double iou = circle_iou(x, y, size, set[i].x, set[i].y, set[i].size);
    if (iou > best_iou) {
      best_iou = iou;
      best = static_cast<int>(i);
    }
  }
  return {best, best_iou};
}

double angle_difference_deg(double a, double b) {
  double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

// A 2-D affine map x' = A x + t (image pixels).
struct Affine {
  double a00, a01, t0, a10, a11, t1;
  void apply(double x, double y, double& ox, double& oy) const {
    ox = a00 * x + a01 * y + t0;
    oy = a10 * x + a11 * y + t1;
  }
  cv::Mat mat() const { return (cv::Mat_<double>(2, 3) << a00, a01, t0, a10, a11, t1); }
};

// Rotates `src` by `angle_deg` (from +x towards +y, i.e. clockwise on screen) about its centre into a
// canvas as large as its diagonal, so nothing is cut off; the mask goes along (nearest neighbour).
Affine rotate_into_canvas(const cv::Mat& src, const cv::Mat& src_mask, double angle_deg, cv::Mat& dst,
                          cv::Mat& dst_mask) {
  const double diag = std::hypot(src.cols, src.rows);
  const int side = static_cast<int>(std::lround(diag));
  const double a = angle_deg * kPi / 180.0;
  const double c = std::cos(a), s = std::sin(a);
  const double sx = 0.5 * src.cols, sy = 0.5 * src.rows, d = 0.5 * diag;
  const Affine m{c, -s, d - (c * sx - s * sy), s, c, d - (s * sx + c * sy)};
  cv::warpAffine(src, dst, m.mat(), cv::Size(side, side), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::warpAffine(src_mask, dst_mask, m.mat(), cv::Size(side, side), cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                 cv::Scalar(0));
  return m;
}

// Mask with a border of `border` px set to 0 (OpenCV's rotation tests use 16 px).
cv::Mat border_mask(const cv::Mat& img, int border) {
  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(border, border, img.cols - 2 * border, img.rows - 2 * border)).setTo(cv::Scalar(255));
  return mask;
}

bool in_mask(const cv::Mat& mask, double x, double y) {
  if (mask.empty()) return true;
  const int u = static_cast<int>(std::lround(x)), v = static_cast<int>(std::lround(y));
  return u >= 0 && v >= 0 && u < mask.cols && v < mask.rows && mask.at<std::uint8_t>(v, u) != 0;
}

using Detector = std::function<std::vector<Kp>(const cv::Mat& image, const cv::Mat& mask)>;

std::vector<Kp> surf_detect(const cv::Mat& image, const cv::Mat& mask, const SurfParams& params = {}) {
  const IntegralImage ii = integral_image(to_image(image));
  std::vector<Kp> out;
  for (const SurfKeypoint& k : detect_surf_keypoints(ii, params))
    if (in_mask(mask, k.x, k.y)) out.push_back({k.x, k.y, k.size, k.orientation * 180.0 / kPi});
  return out;
}

std::vector<Kp> sift_detect(const cv::Mat& image, const cv::Mat& mask) {
  static const cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kps;
  sift->detect(image, kps, mask);
  std::vector<Kp> out;
  for (const cv::KeyPoint& k : kps) out.push_back({k.pt.x, k.pt.y, k.size, k.angle});
  return out;
}

struct RotationResult {
  int angle = 0;
  std::size_t count0 = 0, count1 = 0;
  double match_ratio = 0.0;       // repeated keypoints / keypoints of the original image
  double angle_inliers = 0.0;     // repeated keypoints with orientation within 15 deg / repeated
};

// OpenCV-style rotation repeatability over 0, 15, ..., 345 degrees.
std::vector<RotationResult> rotation_repeatability(const cv::Mat& image0, const Detector& detect) {
  const cv::Mat mask0 = border_mask(image0, 16);
  const std::vector<Kp> kp0 = detect(image0, mask0);
  std::vector<RotationResult> results;
  for (int angle = 0; angle < 360; angle += 15) {
    cv::Mat image1, mask1;
    const Affine m = rotate_into_canvas(image0, mask0, angle, image1, mask1);
    const std::vector<Kp> kp1 = detect(image1, mask1);
    int matched = 0, angle_ok = 0;
    for (const Kp& k : kp0) {
      double x = 0.0, y = 0.0;
      m.apply(k.x, k.y, x, y);
      const auto [j, iou] = best_overlap(x, y, k.size, kp1);
      if (j < 0 || iou < 0.5) continue;
      ++matched;
      if (angle_difference_deg(std::fmod(k.angle_deg + angle, 360.0), kp1[static_cast<std::size_t>(j)].angle_deg) <
          15.0)
        ++angle_ok;
    }
    RotationResult r;
    r.angle = angle;
    r.count0 = kp0.size();
    r.count1 = kp1.size();
    r.match_ratio = kp0.empty() ? 0.0 : static_cast<double>(matched) / kp0.size();
    r.angle_inliers = matched ? static_cast<double>(angle_ok) / matched : 0.0;
    results.push_back(r);
  }
  return results;
}

struct ScaleResult {
  double scale = 1.0;
  std::size_t count0 = 0, count1 = 0;
  double match_ratio = 0.0;   // repeated keypoints / keypoints of the reduced image
  double size_inliers = 0.0;  // repeated keypoints whose sizes agree within 0.8 / repeated
};

// OpenCV-style scale repeatability: the image reduced by 1.5, 2, 2.5 (INTER_LINEAR_EXACT); keypoints
// of the reduced image are mapped back (pixel centres: x0 = (x1 + 0.5) k - 0.5, size * k) and
// looked up among the keypoints of the original.
std::vector<ScaleResult> scale_repeatability(const cv::Mat& image0, const Detector& detect) {
  const std::vector<Kp> kp0 = detect(image0, cv::Mat());
  std::vector<ScaleResult> results;
  for (const double k : {1.5, 2.0, 2.5}) {
    cv::Mat image1;
    cv::resize(image0, image1, cv::Size(), 1.0 / k, 1.0 / k, cv::INTER_LINEAR_EXACT);
    const std::vector<Kp> kp1 = detect(image1, cv::Mat());
    int matched = 0, size_ok = 0;
    for (const Kp& p : kp1) {
      const double x = (p.x + 0.5) * k - 0.5, y = (p.y + 0.5) * k - 0.5, size = p.size * k;
      const auto [j, iou] = best_overlap(x, y, size, kp0);
      if (j < 0 || iou < 0.5) continue;
      ++matched;
      const double s0 = kp0[static_cast<std::size_t>(j)].size;
      if (std::min(s0, size) > 0.8 * std::max(s0, size)) ++size_ok;
    }
    ScaleResult r;
    r.scale = k;
    r.count0 = kp0.size();
    r.count1 = kp1.size();
    r.match_ratio = kp1.empty() ? 0.0 : static_cast<double>(matched) / kp1.size();
    r.size_inliers = matched ? static_cast<double>(size_ok) / matched : 0.0;
    results.push_back(r);
  }
  return results;
}

double mean_match_ratio(const std::vector<RotationResult>& r) {
  double s = 0.0;
  for (const auto& x : r) s += x.match_ratio;
  return r.empty() ? 0.0 : s / r.size();
}
double mean_match_ratio(const std::vector<ScaleResult>& r) {
  double s = 0.0;
  for (const auto& x : r) s += x.match_ratio;
  return r.empty() ? 0.0 : s / r.size();
}
double min_match_ratio(const std::vector<RotationResult>& r) {
  double m = 1.0;
  for (const auto& x : r) m = std::min(m, x.match_ratio);
  return m;
}
double min_match_ratio(const std::vector<ScaleResult>& r) {
  double m = 1.0;
  for (const auto& x : r) m = std::min(m, x.match_ratio);
  return m;
}

// The image of every invariance test: 400 x 300 px, seed 2024.
const cv::Mat& test_image() {
  static const cv::Mat img = make_textured_image(400, 300, 2024u);
  return img;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Integral image

TEST(SurfIntegralImage, BoxSumsMatchBruteForce) {
  Rng rng(7u);
  Image<std::uint8_t> img(37, 23, 1);
  for (auto& p : img.data) p = static_cast<std::uint8_t>(rng.uniform(0.0, 256.0));
  const IntegralImage ii = integral_image(img);
  ASSERT_EQ(ii.width, 37);
  ASSERT_EQ(ii.height, 23);
  ASSERT_EQ(ii.sums.size(), 38u * 24u);
  // Zero first row and column; last entry is the total.
  double total = 0.0;
  for (auto p : img.data) total += p;
  EXPECT_EQ(ii.sums.back(), total);
  for (int u = 0; u <= 37; ++u) EXPECT_EQ(ii.sums[static_cast<std::size_t>(u)], 0.0);
  for (int trial = 0; trial < 500; ++trial) {
    // Boxes partly outside the image are clipped.
    const int x0 = static_cast<int>(rng.uniform(-5.0, 40.0)), x1 = static_cast<int>(rng.uniform(-5.0, 42.0));
    const int y0 = static_cast<int>(rng.uniform(-5.0, 26.0)), y1 = static_cast<int>(rng.uniform(-5.0, 28.0));
    double brute = 0.0;
    int n = 0;
    for (int v = std::max(y0, 0); v <= std::min(y1, 22); ++v)
      for (int u = std::max(x0, 0); u <= std::min(x1, 36); ++u) {
        brute += img.at(u, v);
        ++n;
      }
    // Exact for 8-bit input (integer sums in double).
    EXPECT_EQ(ii.box_sum(x0, y0, x1, y1), brute) << x0 << " " << y0 << " " << x1 << " " << y1;
    int count = -1;
    const double mean = ii.box_mean(x0, y0, x1, y1, &count);
    EXPECT_EQ(count, n);
    if (n > 0) {
      EXPECT_DOUBLE_EQ(mean, brute / n);
    }
  }
}

TEST(SurfIntegralImage, FloatInputAndBadInput) {
  Image<float> img(4, 3, 1);
  for (std::size_t i = 0; i < img.data.size(); ++i) img.data[i] = 0.25f * static_cast<float>(i);
  const IntegralImage ii = integral_image(img);
  EXPECT_DOUBLE_EQ(ii.box_sum(0, 0, 3, 2), 0.25 * 66.0);
  EXPECT_DOUBLE_EQ(ii.box_sum(1, 1, 2, 2), 0.25 * (5 + 6 + 9 + 10));
  EXPECT_THROW(integral_image(Image<float>()), std::invalid_argument);
  EXPECT_THROW(integral_image(Image<std::uint8_t>(4, 4, 3)), std::invalid_argument);
}

TEST(SurfParams, InvalidParametersThrow) {
  const IntegralImage ii = integral_image(Image<std::uint8_t>(64, 64, 1, 10));
  SurfParams p;
  p.octaves = 0;
  EXPECT_THROW(detect_surf_keypoints(ii, p), std::invalid_argument);
  p = {};
  p.layers_per_octave = 2;
  EXPECT_THROW(detect_surf_keypoints(ii, p), std::invalid_argument);
  p = {};
  p.initial_step = 0;
  EXPECT_THROW(detect_surf_keypoints(ii, p), std::invalid_argument);
  p = {};
  p.hessian_threshold = -1.0;
  EXPECT_THROW(detect_surf_keypoints(ii, p), std::invalid_argument);
  p = {};
  p.descriptor_sigma = 0.0;
  EXPECT_THROW(compute_surf_descriptors(ii, {}, p), std::invalid_argument);
  // A flat image has no keypoints.
  EXPECT_TRUE(detect_surf_keypoints(ii).empty());
}

// ---------------------------------------------------------------------------------------------
// Detector on single blobs

// Where the area-normalised box-filter det(H) of Bay et al. peaks for a Gaussian blob of standard
// deviation sigma_b, in the continuous limit. At the blob centre Dxy = 0 and Dxx = Dyy; with the
// lobe length l = L / 3 (px) and t = l / sigma_b, Dxx / L^2 is proportional to
//   f(t) = [2 Phi(1.5 t) - 6 Phi(0.5 t) + 2] (2 Phi(t) - 1) / t^2
// (the +1 / -2 / +1 lobes along x over |x| < 1.5 l, the 2l-wide lobe side along y; Phi is the
// standard normal CDF). The maximum of |f| gives l = t* sigma_b and s = 1.2 L / 9 = 0.4 t* sigma_b.
// (A Gaussian derivative detector would give s = sigma_b; the boxes are "wider" than sigma = 1.2.)
double box_filter_blob_scale_ratio() {
  auto phi = [](double z) { return 0.5 * (1.0 + std::erf(z / std::sqrt(2.0))); };
  double best_t = 0.0, best = -1.0;
  for (double t = 0.2; t < 6.0; t += 1e-4) {
    const double f = std::abs((2.0 * phi(1.5 * t) - 6.0 * phi(0.5 * t) + 2.0) * (2.0 * phi(t) - 1.0)) / (t * t);
    if (f > best) {
      best = f;
      best_t = t;
    }
  }
  return 0.4 * best_t;
}

TEST(SurfDetector, BoxFilterBlobScaleRatio) {
  // Derived above: s / sigma_b = 0.673 for Bay's lobe layout.
  EXPECT_NEAR(box_filter_blob_scale_ratio(), 0.673, 0.002);
}

// A single bright Gaussian blob: the strongest keypoint sits at the centre (sub-pixel), at the
// scale predicted by box_filter_blob_scale_ratio() within 15 %, with a negative Laplacian.
TEST(SurfDetector, GaussianBlobPositionScaleAndSign) {
  const double ratio = box_filter_blob_scale_ratio();
  for (const double sigma : {3.0, 4.5, 6.5, 9.0, 13.0}) {
    const double cx = 128.3, cy = 127.6;
    for (const int step : {1, 2}) {
      SurfParams p;
      p.initial_step = step;
      const Image<std::uint8_t> bright = gaussian_blob(256, 256, cx, cy, sigma, 40.0, 180.0);
      const IntegralImage ii = integral_image(bright);
      const std::vector<SurfKeypoint> kps = detect_surf_keypoints(ii, p);
      ASSERT_FALSE(kps.empty()) << "sigma " << sigma;
      const auto strongest = std::max_element(
          kps.begin(), kps.end(), [](const SurfKeypoint& a, const SurfKeypoint& b) { return a.response < b.response; });
      std::printf("blob sigma %4.1f step %d: %zu keypoints, strongest at (%.3f, %.3f), s %.3f = %.3f sigma "
                  "(predicted %.3f), octave %d\n",
                  sigma, step, kps.size(), strongest->x, strongest->y, strongest->scale, strongest->scale / sigma, ratio,
                  strongest->octave);
      EXPECT_NEAR(strongest->x, cx, 0.2) << "sigma " << sigma << " step " << step;
      EXPECT_NEAR(strongest->y, cy, 0.2) << "sigma " << sigma << " step " << step;
      EXPECT_NEAR(strongest->scale / (ratio * sigma), 1.0, 0.15) << "sigma " << sigma << " step " << step;
      EXPECT_EQ(strongest->laplacian, -1) << "a bright blob has a negative Laplacian";
      EXPECT_NEAR(strongest->size, strongest->scale * 9.0 / 1.2, 1e-9);
    }
  }
}

TEST(SurfDetector, DarkBlobHasPositiveLaplacian) {
  const Image<std::uint8_t> dark = gaussian_blob(160, 160, 80.0, 80.0, 4.0, 220.0, -180.0);
  const std::vector<SurfKeypoint> kps = detect_surf_keypoints(integral_image(dark));
  ASSERT_FALSE(kps.empty());
  const auto strongest = std::max_element(
      kps.begin(), kps.end(), [](const SurfKeypoint& a, const SurfKeypoint& b) { return a.response < b.response; });
  EXPECT_NEAR(strongest->x, 80.0, 0.5);
  EXPECT_NEAR(strongest->y, 80.0, 0.5);
  EXPECT_EQ(strongest->laplacian, 1);
}

TEST(SurfDetector, UprightGivesZeroOrientation) {
  SurfParams p;
  p.upright = true;
  const SurfFeatures f = detect_and_describe_surf(to_image(test_image()), p);
  ASSERT_GT(f.keypoints.size(), 50u);
  for (const SurfKeypoint& k : f.keypoints) EXPECT_EQ(k.orientation, 0.0);
}

TEST(SurfDetector, KeypointFieldsAreConsistent) {
  const SurfFeatures f = detect_and_describe_surf(to_image(test_image()));
  ASSERT_GT(f.keypoints.size(), 100u);
  ASSERT_EQ(f.keypoints.size(), f.descriptors.size());
  const SurfParams p;
  for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
    const SurfKeypoint& k = f.keypoints[i];
    EXPECT_GE(k.orientation, 0.0);
    EXPECT_LT(k.orientation, 2.0 * kPi);
    EXPECT_GT(k.response, p.hessian_threshold);
    EXPECT_TRUE(k.laplacian == 1 || k.laplacian == -1);
    EXPECT_NEAR(k.scale, 1.2 * k.size / 9.0, 1e-12);
    EXPECT_GE(k.layer, 1);
    EXPECT_LE(k.layer, p.layers_per_octave - 2);
    // Whole filter inside the image: the centre is at least half a filter side from the border.
    EXPECT_GE(k.x, 0.5 * k.size - 0.5);
    EXPECT_LE(k.x, 399.0 - 0.5 * k.size + 0.5);
    EXPECT_GE(k.y, 0.5 * k.size - 0.5);
    EXPECT_LE(k.y, 299.0 - 0.5 * k.size + 0.5);
    double norm = 0.0;
    for (float d : f.descriptors[i]) norm += static_cast<double>(d) * d;
    EXPECT_NEAR(norm, 1.0, 1e-5);
  }
}

TEST(Surf, Deterministic) {
  const Image<std::uint8_t> img = to_image(test_image());
  const SurfFeatures a = detect_and_describe_surf(img);
  const SurfFeatures b = detect_and_describe_surf(img);
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    EXPECT_EQ(a.keypoints[i].x, b.keypoints[i].x);
    EXPECT_EQ(a.keypoints[i].y, b.keypoints[i].y);
    EXPECT_EQ(a.keypoints[i].size, b.keypoints[i].size);
    EXPECT_EQ(a.keypoints[i].orientation, b.keypoints[i].orientation);
    EXPECT_EQ(a.keypoints[i].response, b.keypoints[i].response);
    EXPECT_EQ(a.descriptors[i], b.descriptors[i]);
  }
  // The float path with the same intensities gives the same keypoints.
  Image<float> imgf(img.width, img.height, 1);
  for (std::size_t i = 0; i < img.data.size(); ++i) imgf.data[i] = img.data[i];
  const SurfFeatures c = detect_and_describe_surf(imgf);
  ASSERT_EQ(a.keypoints.size(), c.keypoints.size());
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) EXPECT_EQ(a.keypoints[i].x, c.keypoints[i].x);
}

// An exact quarter turn maps the sampling grid of every octave onto itself when (W - 1) and (H - 1)
// are multiples of the largest step (here 401 x 289 px, steps up to 16), and 8-bit integral images
// are exact, so every keypoint must reappear at the mapped position with orientation + 90 degrees.
TEST(Surf, ExactQuarterTurnMapsEveryKeypoint) {
  const cv::Mat img = make_textured_image(401, 289, 99u);
  cv::Mat turned;
  cv::rotate(img, turned, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (H - 1 - y, x): +90 deg, +x towards +y
  for (const int step : {1, 2}) {
    SurfParams p;
    p.initial_step = step;
    const SurfFeatures a = detect_and_describe_surf(to_image(img), p);
    const SurfFeatures b = detect_and_describe_surf(to_image(turned), p);
    EXPECT_EQ(a.keypoints.size(), b.keypoints.size());
    std::size_t found = 0, same_angle = 0, same_descriptor = 0;
    for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
      const SurfKeypoint& k = a.keypoints[i];
      const double x = 288.0 - k.y, y = k.x;
      for (std::size_t j = 0; j < b.keypoints.size(); ++j) {
        const SurfKeypoint& q = b.keypoints[j];
        if (std::abs(q.x - x) > 1e-6 || std::abs(q.y - y) > 1e-6 || std::abs(q.size - k.size) > 1e-6) continue;
        ++found;
        EXPECT_EQ(q.laplacian, k.laplacian);
        if (angle_difference_deg(q.orientation * 180.0 / kPi, k.orientation * 180.0 / kPi + 90.0) < 1e-3)
          ++same_angle;
        double d2 = 0.0;
        for (int e = 0; e < kSurfDescriptorLength; ++e) d2 += std::pow(a.descriptors[i][e] - b.descriptors[j][e], 2);
        if (d2 < 1e-6) ++same_descriptor;
        break;
      }
    }
    std::printf("quarter turn, step %d: %zu keypoints, %zu mapped, %zu same angle, %zu same descriptor\n", step,
                a.keypoints.size(), found, same_angle, same_descriptor);
    EXPECT_EQ(found, a.keypoints.size());
    // Rounding of sample positions exactly half-way between pixels may differ after the turn.
    EXPECT_GE(same_angle, a.keypoints.size() * 99 / 100);
    EXPECT_GE(same_descriptor, a.keypoints.size() * 98 / 100);
  }
}

// On a linear ramp I = 2 (x cos a + y sin a) every Haar response points along a, so the orientation
// must be a (the convention: radians from +x towards +y), and in the keypoint frame every response is
// (du, dv) = (|grad| (k + 1), 0) whatever a is: the descriptor is the same for every a.
TEST(SurfOrientation, RampGivesItsDirectionAndAnInvariantDescriptor) {
  SurfDescriptor reference{};
  bool have_reference = false;
  for (const double deg : {0.0, 30.0, 100.0, 200.0, 315.0}) {
    const double a = deg * kPi / 180.0;
    Image<float> img(200, 200, 1);
    for (int v = 0; v < 200; ++v)
      for (int u = 0; u < 200; ++u)
        img.at(u, v) = static_cast<float>(2.0 * ((u - 100) * std::cos(a) + (v - 100) * std::sin(a)) + 600.0);
    const IntegralImage ii = integral_image(img);
    for (const bool bilinear : {true, false}) {
      SurfParams p;
      p.orientation_bilinear = bilinear;
      SurfKeypoint kp;
      kp.x = 100.3;
      kp.y = 99.8;
      kp.scale = 2.2;
      kp.size = kp.scale * 9.0 / 1.2;
      kp.orientation = surf_orientation(ii, kp, p);
      EXPECT_LT(angle_difference_deg(kp.orientation * 180.0 / kPi, deg), 0.01) << deg << " deg";
      const SurfDescriptor d = compute_surf_descriptor(ii, kp, p);
      for (int cell = 0; cell < 16; ++cell) {
        EXPECT_GT(d[4 * cell], 0.0f);
        EXPECT_NEAR(d[4 * cell], d[4 * cell + 2], 1e-5);  // sum du = sum |du|
        EXPECT_NEAR(d[4 * cell + 1], 0.0, 1e-4);           // sum dv = 0
        EXPECT_NEAR(d[4 * cell + 3], 0.0, 1e-4);
      }
      if (!have_reference) {
        reference = d;
        have_reference = true;
      }
      for (int e = 0; e < kSurfDescriptorLength; ++e) EXPECT_NEAR(d[e], reference[e], 1e-4) << deg << " deg";
    }
  }
}

TEST(SurfOrientation, UnusableKeypointsGiveZeros) {
  const IntegralImage ii = integral_image(Image<std::uint8_t>(50, 50, 1, 7));
  SurfKeypoint kp;
  kp.x = std::nan("");
  kp.y = 10.0;
  kp.scale = 2.0;
  EXPECT_EQ(surf_orientation(ii, kp), 0.0);
  EXPECT_EQ(compute_surf_descriptor(ii, kp), SurfDescriptor{});
  kp.x = 10.0;
  kp.scale = 0.0;
  EXPECT_EQ(compute_surf_descriptor(ii, kp), SurfDescriptor{});
  // A flat window has no gradient: all-zero descriptor, orientation 0.
  kp.scale = 2.0;
  EXPECT_EQ(surf_orientation(ii, kp), 0.0);
  EXPECT_EQ(compute_surf_descriptor(ii, kp), SurfDescriptor{});
  // An integral image with the wrong number of sums is rejected.
  IntegralImage broken = ii;
  broken.sums.pop_back();
  EXPECT_THROW(detect_surf_keypoints(broken), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Matching

TEST(SurfMatching, RatioTestAndLaplacianSign) {
  auto unit = [](int axis, float other = 0.0f, int other_axis = 1) {
    SurfDescriptor d{};
    d[static_cast<std::size_t>(axis)] = 1.0f;
    d[static_cast<std::size_t>(other_axis)] = other;
    float n = 0.0f;
    for (float v : d) n += v * v;
    for (float& v : d) v /= std::sqrt(n);
    return d;
  };
  SurfFeatures query, train;
  SurfKeypoint plus, minus;
  plus.laplacian = 1;
  minus.laplacian = -1;
  // Query 0 (+): distinct nearest train 0 (+); train 1 (-) is identical but of the other sign.
  query.keypoints = {plus, plus, minus};
  query.descriptors = {unit(0), unit(2), unit(3)};
  // Query 1 (+): two train features (2, 3) at nearly the same distance -> fails the ratio test.
  // Query 2 (-): its only candidate of sign - is train 1.
  train.keypoints = {plus, minus, plus, plus};
  train.descriptors = {unit(0, 0.1f), unit(0), unit(2, 0.5f, 4), unit(2, 0.5f, 5)};
  const std::vector<SurfMatch> m = match_surf(query, train);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].query, 0);
  EXPECT_EQ(m[0].train, 0);
  EXPECT_GT(m[0].distance, 0.0);
  EXPECT_EQ(m[1].query, 2);
  EXPECT_EQ(m[1].train, 1);
  EXPECT_TRUE(std::isinf(m[1].second_distance));
  // Without the sign shortcut query 0 finds the identical train 1.
  SurfMatchParams any_sign;
  any_sign.same_laplacian_only = false;
  const std::vector<SurfMatch> m2 = match_surf(query, train, any_sign);
  ASSERT_FALSE(m2.empty());
  EXPECT_EQ(m2[0].train, 1);
  EXPECT_EQ(m2[0].distance, 0.0);
  // Mismatched sizes throw.
  train.descriptors.pop_back();
  EXPECT_THROW(match_surf(query, train), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Invariance (OpenCV's detector / descriptor test protocol)

TEST(SurfInvariance, RotationRepeatability) {
  const auto results =
      rotation_repeatability(test_image(), [](const cv::Mat& im, const cv::Mat& mask) { return surf_detect(im, mask); });
  for (const RotationResult& r : results) {
    std::printf("SURF rotation %3d deg: keypoints %zu / %zu, match ratio %.3f, angle inliers %.3f\n", r.angle,
                r.count0, r.count1, r.match_ratio, r.angle_inliers);
    EXPECT_GE(r.count0, 15u);
    EXPECT_GE(r.match_ratio, 0.40) << "angle " << r.angle;
    EXPECT_GE(r.angle_inliers, 0.76) << "angle " << r.angle;
  }
  std::printf("SURF rotation: mean match ratio %.3f, min %.3f\n", mean_match_ratio(results), min_match_ratio(results));
}

TEST(SurfInvariance, ScaleRepeatability) {
  const auto results =
      scale_repeatability(test_image(), [](const cv::Mat& im, const cv::Mat& mask) { return surf_detect(im, mask); });
  for (const ScaleResult& r : results) {
    std::printf("SURF scale %.1f: keypoints %zu / %zu, match ratio %.3f, size inliers %.3f\n", r.scale, r.count0,
                r.count1, r.match_ratio, r.size_inliers);
    EXPECT_GE(r.count1, 15u);
    EXPECT_LE(r.count1, r.count0);
    EXPECT_GE(r.match_ratio, 0.64) << "scale " << r.scale;
  }
}

// OpenCV's descriptor rotation test: the keypoints of the original image are carried into the rotated
// image by the known transform (orientation re-estimated there), described, and every original
// descriptor is matched to its nearest neighbour; an inlier lands within 3 px of the true position
// (OpenCV counts IoU >= 0.5 of the circles; printed too). End to end (independent detection in both
// images, default ratio test), a match is correct when the circles overlap with IoU >= 0.5 (within
// 3 px printed too: large keypoints are often a few px off and still the same blob).
TEST(SurfInvariance, DescriptorRotation) {
  const cv::Mat& image0 = test_image();
  const cv::Mat mask0 = border_mask(image0, 16);
  const IntegralImage ii0 = integral_image(to_image(image0));
  SurfFeatures f0;
  for (const SurfKeypoint& k : detect_surf_keypoints(ii0))
    if (in_mask(mask0, k.x, k.y)) f0.keypoints.push_back(k);
  f0.descriptors = compute_surf_descriptors(ii0, f0.keypoints);
  ASSERT_GE(f0.keypoints.size(), 15u);
  SurfMatchParams nearest;
  nearest.max_ratio = 2.0;  // > 1: every nearest neighbour
  double worst = 1.0, worst_e2e = 1.0;
  for (int angle = 0; angle < 360; angle += 15) {
    cv::Mat image1, mask1;
    const Affine m = rotate_into_canvas(image0, mask0, angle, image1, mask1);
    const IntegralImage ii1 = integral_image(to_image(image1));
    SurfFeatures f1;
    f1.keypoints = f0.keypoints;
    for (SurfKeypoint& k : f1.keypoints) {
      const double x0 = k.x, y0 = k.y;
      m.apply(x0, y0, k.x, k.y);
      k.orientation = surf_orientation(ii1, k);
    }
    f1.descriptors = compute_surf_descriptors(ii1, f1.keypoints);
    const std::vector<SurfMatch> matches = match_surf(f0, f1, nearest);
    int inliers = 0, iou_inliers = 0;
    for (const SurfMatch& mt : matches) {
      const SurfKeypoint& truth = f1.keypoints[static_cast<std::size_t>(mt.query)];
      const SurfKeypoint& got = f1.keypoints[static_cast<std::size_t>(mt.train)];
      if (std::hypot(truth.x - got.x, truth.y - got.y) <= 3.0) ++inliers;
      if (circle_iou(truth.x, truth.y, truth.size, got.x, got.y, got.size) >= 0.5) ++iou_inliers;
    }
    const double ratio = static_cast<double>(inliers) / f0.keypoints.size();
    const double iou_ratio = static_cast<double>(iou_inliers) / f0.keypoints.size();

    // End to end: detect in the rotated image, ratio-test matching.
    SurfFeatures g1;
    for (const SurfKeypoint& k : detect_surf_keypoints(ii1))
      if (in_mask(mask1, k.x, k.y)) g1.keypoints.push_back(k);
    g1.descriptors = compute_surf_descriptors(ii1, g1.keypoints);
    const std::vector<SurfMatch> e2e = match_surf(f0, g1);
    int correct = 0, within_3px = 0;
    for (const SurfMatch& mt : e2e) {
      const SurfKeypoint& a = f0.keypoints[static_cast<std::size_t>(mt.query)];
      const SurfKeypoint& b = g1.keypoints[static_cast<std::size_t>(mt.train)];
      double x = 0.0, y = 0.0;
      m.apply(a.x, a.y, x, y);
      if (circle_iou(x, y, a.size, b.x, b.y, b.size) >= 0.5) ++correct;
      if (std::hypot(b.x - x, b.y - y) <= 3.0) ++within_3px;
    }
    const double precision = e2e.empty() ? 0.0 : static_cast<double>(correct) / e2e.size();
    const double precision_3px = e2e.empty() ? 0.0 : static_cast<double>(within_3px) / e2e.size();
    std::printf("SURF descriptor rotation %3d deg: NN inliers %.3f (%d / %zu; IoU %.3f); end to end %zu matches, "
                "%.3f correct (IoU), %.3f within 3 px\n",
                angle, ratio, inliers, f0.keypoints.size(), iou_ratio, e2e.size(), precision, precision_3px);
    EXPECT_GE(ratio, 0.83) << "angle " << angle;
    EXPECT_GE(precision, 0.83) << "angle " << angle;
    worst = std::min(worst, ratio);
    worst_e2e = std::min(worst_e2e, precision);
  }
  std::printf("SURF descriptor rotation: worst NN inlier ratio %.3f, worst end-to-end precision %.3f\n", worst,
              worst_e2e);
}

// ---------------------------------------------------------------------------------------------
// Comparison with OpenCV's SIFT: repeatability asserted (the speed is tests/bench/bench_perception.cpp,
// BM_SurfDetectDescribe / BM_SiftDetectDescribe)

TEST(SurfVsSift, RepeatabilityNoWorseThanSift) {
  const cv::Mat& image = test_image();

  const Detector surf = [](const cv::Mat& im, const cv::Mat& mask) { return surf_detect(im, mask); };
  const auto surf_rot = rotation_repeatability(image, surf);
  const auto surf_scale = scale_repeatability(image, surf);
  const auto sift_rot = rotation_repeatability(image, sift_detect);
  const auto sift_scale = scale_repeatability(image, sift_detect);
  // Repeatability falls as weaker keypoints are let in, and SURF's default threshold keeps fewer than
  // SIFT: SURF once more at a threshold of 40, where it keeps about as many as SIFT (325 vs 339 on
  // the original image).
  SurfParams many;
  many.hessian_threshold = 40.0;
  const Detector surf_many = [&many](const cv::Mat& im, const cv::Mat& mask) { return surf_detect(im, mask, many); };
  const auto many_rot = rotation_repeatability(image, surf_many);
  const auto many_scale = scale_repeatability(image, surf_many);
  for (const RotationResult& r : sift_rot)
    std::printf("SIFT rotation %3d deg: keypoints %zu / %zu, match ratio %.3f, angle inliers %.3f\n", r.angle,
                r.count0, r.count1, r.match_ratio, r.angle_inliers);
  for (const ScaleResult& r : sift_scale)
    std::printf("SIFT scale %.1f: keypoints %zu / %zu, match ratio %.3f, size inliers %.3f\n", r.scale, r.count0,
                r.count1, r.match_ratio, r.size_inliers);

  std::printf("  rotation repeatability (mean / min over 0..345 deg): SURF %.3f / %.3f, SIFT %.3f / %.3f "
              "(keypoints in the masked original: SURF %zu, SIFT %zu)\n",
              mean_match_ratio(surf_rot), min_match_ratio(surf_rot), mean_match_ratio(sift_rot),
              min_match_ratio(sift_rot), surf_rot.front().count0, sift_rot.front().count0);
  std::printf("  scale repeatability (mean / min over 1.5, 2, 2.5):   SURF %.3f / %.3f, SIFT %.3f / %.3f\n",
              mean_match_ratio(surf_scale), min_match_ratio(surf_scale), mean_match_ratio(sift_scale),
              min_match_ratio(sift_scale));
  for (std::size_t i = 0; i < surf_scale.size(); ++i)
    std::printf("    scale %.1f: SURF %.3f (%zu keypoints), SIFT %.3f (%zu)\n", surf_scale[i].scale,
                surf_scale[i].match_ratio, surf_scale[i].count1, sift_scale[i].match_ratio, sift_scale[i].count1);
  std::printf("  SURF at threshold %.0f (%zu / %zu keypoints): rotation %.3f / %.3f, scale %.3f / %.3f\n",
              many.hessian_threshold, many_rot.front().count0, many_scale.front().count0, mean_match_ratio(many_rot),
              min_match_ratio(many_rot), mean_match_ratio(many_scale), min_match_ratio(many_scale));
  // The goal: repeatability no worse than SIFT's, on the same images in the same run. Both
  // detectors are deterministic on these fixed images (the figures repeat to the last digit), so no
  // tolerance. Their speed is the benchmark's (tests/bench/bench_perception.cpp: BM_SurfDetectDescribe,
  // BM_SiftDetectDescribe).
  EXPECT_GE(mean_match_ratio(surf_rot), mean_match_ratio(sift_rot));
  EXPECT_GE(mean_match_ratio(surf_scale), mean_match_ratio(sift_scale));
  ASSERT_EQ(surf_scale.size(), sift_scale.size());
  for (std::size_t i = 0; i < surf_scale.size(); ++i)
    EXPECT_GE(surf_scale[i].match_ratio, sift_scale[i].match_ratio) << "scale " << surf_scale[i].scale;
  // And with about as many keypoints as SIFT.
  EXPECT_GE(mean_match_ratio(many_rot), mean_match_ratio(sift_rot));
  EXPECT_GE(mean_match_ratio(many_scale), mean_match_ratio(sift_scale));
}

}  // namespace surf_test
