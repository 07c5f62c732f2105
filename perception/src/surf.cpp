#include "twinrig/perception/surf.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace twinrig::perception {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
/// Sanity limits on the parameters (not from the paper): beyond them the filters overflow an int
/// long before they would fit into any image.
constexpr int kMaxOctaves = 16;
constexpr int kMaxLayersPerOctave = 64;
constexpr int kMaxInitialStep = 1024;

void validate(const SurfParams& p) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("SurfParams: " + what); };
  if (!(p.hessian_threshold >= 0.0) || !std::isfinite(p.hessian_threshold))
    fail("hessian_threshold must be finite and >= 0, got " + std::to_string(p.hessian_threshold));
  if (p.octaves < 1 || p.octaves > kMaxOctaves)
    fail("octaves must be in [1, " + std::to_string(kMaxOctaves) + "], got " + std::to_string(p.octaves));
  if (p.layers_per_octave < 3 || p.layers_per_octave > kMaxLayersPerOctave)
    fail("layers_per_octave must be in [3, " + std::to_string(kMaxLayersPerOctave) + "], got " +
         std::to_string(p.layers_per_octave));
  if (p.initial_step < 1 || p.initial_step > kMaxInitialStep)
    fail("initial_step must be in [1, " + std::to_string(kMaxInitialStep) + "], got " +
         std::to_string(p.initial_step));
  if (!(p.orientation_sigma > 0.0) || !std::isfinite(p.orientation_sigma))
    fail("orientation_sigma must be finite and > 0, got " + std::to_string(p.orientation_sigma));
  if (!(p.descriptor_sigma > 0.0) || !std::isfinite(p.descriptor_sigma))
    fail("descriptor_sigma must be finite and > 0, got " + std::to_string(p.descriptor_sigma));
}

template <typename T>
IntegralImage build_integral(const Image<T>& grey) {
  if (grey.empty() || grey.width <= 0 || grey.height <= 0 || grey.channels != 1 ||
      grey.data.size() != static_cast<std::size_t>(grey.width) * grey.height) {
    throw std::invalid_argument("integral_image: expected a non-empty single-channel image, got " +
                                std::to_string(grey.width) + "x" + std::to_string(grey.height) + "x" +
                                std::to_string(grey.channels));
  }
  IntegralImage ii;
  ii.width = grey.width;
  ii.height = grey.height;
  const std::size_t stride = static_cast<std::size_t>(grey.width) + 1;
  ii.sums.assign(stride * (static_cast<std::size_t>(grey.height) + 1), 0.0);
  // Running row sums added to the row above: sums[v+1][u+1] = sums[v][u+1] + sum of row v up to u.
  for (int v = 0; v < grey.height; ++v) {
    double row = 0.0;
    const T* src = grey.data.data() + static_cast<std::size_t>(v) * grey.width;
    const double* above = ii.sums.data() + static_cast<std::size_t>(v) * stride;
    double* out = ii.sums.data() + static_cast<std::size_t>(v + 1) * stride;
    for (int u = 0; u < grey.width; ++u) {
      row += static_cast<double>(src[u]);
      out[u + 1] = above[u + 1] + row;
    }
  }
  return ii;
}

/// Box sum over columns [x0, x1] and rows [y0, y1] (inclusive) that lie inside the image: no checks.
inline double box_unclipped(const double* s, std::size_t stride, int x0, int y0, int x1, int y1) {
  const std::size_t r0 = static_cast<std::size_t>(y0) * stride;
  const std::size_t r1 = static_cast<std::size_t>(y1 + 1) * stride;
  return s[r1 + x1 + 1] - s[r0 + x1 + 1] - s[r1 + x0] + s[r0 + x0];
}

/// Filter side L of layer i in octave o (Bay et al. 2008, sec. 3.3): 9, 15, 21, 27 / 15, 27, 39, 51 / ...
inline int filter_size(int octave, int layer) { return 3 * ((1 << (octave + 1)) * (layer + 1) + 1); }

/// Where one filter size is evaluated on the sampling grid of an octave.
struct LayerGeometry {
  int size = 0;                // filter side L (px)
  int x_begin = 0, x_end = 0;  // grid columns [begin, end) where the whole filter fits
  int y_begin = 0, y_end = 0;  // grid rows [begin, end)
};

/// Range of grid indices g (positions g * step) where a filter of half side `half` fits in [0, n).
inline void valid_range(int n, int step, int half, int& begin, int& end) {
  begin = (half + step - 1) / step;
  end = n - 1 - half < 0 ? 0 : (n - 1 - half) / step + 1;
  if (end < begin) end = begin;
}

LayerGeometry layer_geometry(const IntegralImage& ii, int step, int size) {
  LayerGeometry g;
  g.size = size;
  valid_range(ii.width, step, (size - 1) / 2, g.x_begin, g.x_end);
  valid_range(ii.height, step, (size - 1) / 2, g.y_begin, g.y_end);
  return g;
}

/// Box-filter Hessian responses det(H_approx) of one grid row gy of one layer (Bay et al. 2008,
/// sec. 3.2, fig. 1; parallel-manipulator paper, sec. 3.1.2), written to out[x_begin .. x_end).
/// With l = L / 3 (odd): Dxx is three lobes of l columns by 2l - 1 rows with weights +1, -2, +1
/// along x (computed as the whole 3l x (2l - 1) box minus 3 x the middle lobe); Dyy is the same
/// turned by 90 degrees; Dxy is four l x l lobes in the quadrants around the centre, separated by a
/// zero row and column, +1 where (x - cx)(y - cy) > 0 and -1 elsewhere. Each response is divided by
/// the filter area L^2.
/// `scratch` holds 3 (width + 1) doubles for the unit-step path.
void compute_row(const IntegralImage& ii, int step, const LayerGeometry& geo, int gy, float* out,
                 std::vector<double>& scratch) {
  const int size = geo.size;
  const int l = size / 3;
  const int half = (size - 1) / 2;  // half side of the filter: (3l - 1) / 2
  const int mid = (l - 1) / 2;      // half width of the middle lobe
  const int wide = l - 1;           // half extent of the 2l - 1 lobe side
  const double inv_area = 1.0 / (static_cast<double>(size) * size);
  const double w2 = kSurfHessianDxyWeight * kSurfHessianDxyWeight;
  const std::ptrdiff_t stride = static_cast<std::ptrdiff_t>(ii.width) + 1;
  if (geo.x_end <= geo.x_begin) return;

  // Corner offsets (integral-image columns) relative to the filter centre column x; a box of
  // columns [a, b] uses integral columns a and b + 1.
  const std::ptrdiff_t c_half0 = -half, c_half1 = half + 1;        // whole Dxx box
  const std::ptrdiff_t c_mid0 = -mid, c_mid1 = mid + 1;            // middle Dxx lobe
  const std::ptrdiff_t c_wide0 = -wide, c_wide1 = wide + 1;        // Dyy boxes
  const std::ptrdiff_t c_l0 = -l, c_0 = 0, c_1 = 1, c_l1 = l + 1;  // Dxy lobes

  // Integral-image rows the three filters need at this output row.
  const std::ptrdiff_t y = static_cast<std::ptrdiff_t>(gy) * step;
  const double* base = ii.sums.data();
  const double* r_wide0 = base + (y - wide) * stride;  // Dxx rows [y - wide, y + wide]
  const double* r_wide1 = base + (y + wide + 1) * stride;
  const double* r_half0 = base + (y - half) * stride;  // Dyy rows [y - half, y + half]
  const double* r_half1 = base + (y + half + 1) * stride;
  const double* r_mid0 = base + (y - mid) * stride;  // Dyy middle lobe rows
  const double* r_mid1 = base + (y + mid + 1) * stride;
  const double* r_l0 = base + (y - l) * stride;  // Dxy upper lobes [y - l, y - 1]
  const double* r_0 = base + y * stride;
  const double* r_1 = base + (y + 1) * stride;  // Dxy lower lobes [y + 1, y + l]
  const double* r_l1 = base + (y + l + 1) * stride;

  if (step == 1) {
    // Unit step: first the column strips between the row pairs of each filter, once per column,
    //   D(c) = S(y + wide + 1, c) - S(y - wide, c)                       (Dxx rows)
    //   E(c) = [S(y + half + 1, c) - S(y - half, c)] - 3 [S(y + mid + 1, c) - S(y - mid, c)]   (Dyy)
    //   G(c) = [S(y, c) - S(y - l, c)] - [S(y + l + 1, c) - S(y + 1, c)]   (Dxy upper - lower)
    // then Dxx = D(x + half + 1) - D(x - half) - 3 [D(x + mid + 1) - D(x - mid)],
    // Dyy = E(x + wide + 1) - E(x - wide), Dxy = G(x) - G(x - l) - G(x + l + 1) + G(x + 1):
    // 20 loads per response instead of 32, with the same sums.
    scratch.resize(3 * static_cast<std::size_t>(stride));
    double* d = scratch.data();
    double* e = d + stride;
    double* g = e + stride;
    const std::ptrdiff_t c0 = geo.x_begin - half, c1 = geo.x_end - 1 + half + 1;  // integral columns used
    for (std::ptrdiff_t c = c0; c <= c1; ++c) {
      d[c] = r_wide1[c] - r_wide0[c];
      e[c] = (r_half1[c] - r_half0[c]) - 3.0 * (r_mid1[c] - r_mid0[c]);
      g[c] = (r_0[c] - r_l0[c]) - (r_l1[c] - r_1[c]);
    }
    for (std::ptrdiff_t x = geo.x_begin; x < geo.x_end; ++x) {
      const double dxx = (d[x + c_half1] - d[x + c_half0]) - 3.0 * (d[x + c_mid1] - d[x + c_mid0]);
      const double dyy = e[x + c_wide1] - e[x + c_wide0];
      const double dxy = g[x + c_0] - g[x + c_l0] - g[x + c_l1] + g[x + c_1];
      const double nxx = dxx * inv_area;
      const double nyy = dyy * inv_area;
      const double nxy = dxy * inv_area;
      out[x] = static_cast<float>(nxx * nyy - w2 * nxy * nxy);
    }
    return;
  }

  for (int gx = geo.x_begin; gx < geo.x_end; ++gx) {
    const std::ptrdiff_t x = static_cast<std::ptrdiff_t>(gx) * step;
    auto box = [x](const double* top, const double* bottom, std::ptrdiff_t c0, std::ptrdiff_t c1) {
      return bottom[x + c1] - top[x + c1] - bottom[x + c0] + top[x + c0];
    };
    const double dxx = box(r_wide0, r_wide1, c_half0, c_half1) - 3.0 * box(r_wide0, r_wide1, c_mid0, c_mid1);
    const double dyy = box(r_half0, r_half1, c_wide0, c_wide1) - 3.0 * box(r_mid0, r_mid1, c_wide0, c_wide1);
    const double dxy = box(r_l0, r_0, c_l0, c_0) + box(r_1, r_l1, c_1, c_l1) - box(r_l0, r_0, c_1, c_l1) -
                       box(r_1, r_l1, c_l0, c_0);
    const double nxx = dxx * inv_area;
    const double nyy = dyy * inv_area;
    const double nxy = dxy * inv_area;
    out[gx] = static_cast<float>(nxx * nyy - w2 * nxy * nxy);
  }
}

/// Sign of the Laplacian Dxx + Dyy of the filter of side `size` centred on pixel (x, y) (the whole
/// filter inside the image): +1 if positive, else -1 (Bay et al. 2008, sec. 4.3).
int laplacian_sign(const IntegralImage& ii, int x, int y, int size) {
  const int l = size / 3, half = (size - 1) / 2, mid = (l - 1) / 2, wide = l - 1;
  const std::size_t stride = static_cast<std::size_t>(ii.width) + 1;
  const double* s = ii.sums.data();
  const double dxx = box_unclipped(s, stride, x - half, y - wide, x + half, y + wide) -
                     3.0 * box_unclipped(s, stride, x - mid, y - wide, x + mid, y + wide);
  const double dyy = box_unclipped(s, stride, x - wide, y - half, x + wide, y + half) -
                     3.0 * box_unclipped(s, stride, x - wide, y - mid, x + wide, y + mid);
  return dxx + dyy > 0.0 ? 1 : -1;
}

/// Solves the 3 x 3 symmetric system A x = b by Cramer's rule; false if A is singular.
bool solve3(const double a[3][3], const double b[3], double x[3]) {
  const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                     a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                     a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  if (det == 0.0 || !std::isfinite(det)) return false;
  for (int k = 0; k < 3; ++k) {
    double m[3][3];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m[r][c] = (c == k) ? b[r] : a[r][c];
    x[k] = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
            m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])) /
           det;
    if (!std::isfinite(x[k])) return false;
  }
  return true;
}

/// Angle of (x, y) in [0, 2 pi), from +x towards +y, within 2e-6 rad of std::atan2 (a minimax
/// polynomial for atan on [0, 1], max error 1.7e-6 rad checked numerically, then the octant
/// symmetries). Used to sort the orientation responses, where it is 5x cheaper than std::atan2.
inline double fast_angle(double y, double x) {
  constexpr double kC[6] = {0.99997726, -0.33262347, 0.19354346, -0.11643287, 0.05265332, -0.01172120};
  const double ax = std::abs(x), ay = std::abs(y);
  const double hi = std::max(ax, ay), lo = std::min(ax, ay);
  if (hi == 0.0) return 0.0;
  const double z = lo / hi, z2 = z * z;
  double a = z * (kC[0] + z2 * (kC[1] + z2 * (kC[2] + z2 * (kC[3] + z2 * (kC[4] + z2 * kC[5])))));
  if (ay > ax) a = 0.5 * std::numbers::pi - a;
  if (x < 0.0) a = std::numbers::pi - a;
  if (y < 0.0) a = kTwoPi - a;
  return a >= kTwoPi ? a - kTwoPi : a;
}

/// Nearest pixel (round half up) of a coordinate.
inline int nearest(double v) { return static_cast<int>(std::floor(v + 0.5)); }

/// Haar wavelet responses (dx, dy) at pixel (px, py) with half side k: the wavelet spans 2k + 1
/// pixels with a zero-weight centre column (row), so it is centred exactly on the pixel; the
/// response is mean(right) - mean(left) (mean(lower) - mean(upper) for dy, y down), in intensity
/// units. Near the border the boxes are clipped to the image; a lobe entirely outside gives 0.
inline void haar(const IntegralImage& ii, int px, int py, int k, double& dx, double& dy) {
  if (px - k >= 0 && py - k >= 0 && px + k < ii.width && py + k < ii.height) {
    const std::size_t stride = static_cast<std::size_t>(ii.width) + 1;
    const double* s = ii.sums.data();
    const double inv = 1.0 / (static_cast<double>(k) * (2 * k + 1));
    dx = (box_unclipped(s, stride, px + 1, py - k, px + k, py + k) -
          box_unclipped(s, stride, px - k, py - k, px - 1, py + k)) * inv;
    dy = (box_unclipped(s, stride, px - k, py + 1, px + k, py + k) -
          box_unclipped(s, stride, px - k, py - k, px + k, py - 1)) * inv;
    return;
  }
  int n_plus = 0, n_minus = 0;
  double plus = ii.box_mean(px + 1, py - k, px + k, py + k, &n_plus);
  double minus = ii.box_mean(px - k, py - k, px - 1, py + k, &n_minus);
  dx = (n_plus > 0 && n_minus > 0) ? plus - minus : 0.0;
  plus = ii.box_mean(px - k, py + 1, px + k, py + k, &n_plus);
  minus = ii.box_mean(px - k, py - k, px + k, py - 1, &n_minus);
  dy = (n_plus > 0 && n_minus > 0) ? plus - minus : 0.0;
}

/// Haar responses at a fractional position (px): bilinear blend of the responses at the four
/// surrounding pixels (four times the cost of `haar`).
inline void haar_bilinear(const IntegralImage& ii, double x, double y, int k, double& dx, double& dy) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int px = static_cast<int>(fx), py = static_cast<int>(fy);
  const double ax = x - fx, ay = y - fy;
  double d[4][2];
  haar(ii, px, py, k, d[0][0], d[0][1]);
  haar(ii, px + 1, py, k, d[1][0], d[1][1]);
  haar(ii, px, py + 1, k, d[2][0], d[2][1]);
  haar(ii, px + 1, py + 1, k, d[3][0], d[3][1]);
  const double w[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
  dx = w[0] * d[0][0] + w[1] * d[1][0] + w[2] * d[2][0] + w[3] * d[3][0];
  dy = w[0] * d[0][1] + w[1] * d[1][1] + w[2] * d[2][1] + w[3] * d[3][1];
}

/// Whether a keypoint can be sampled at all: finite position and a positive, finite scale small
/// enough that every sample coordinate fits into an int (anything else yields a zero orientation /
/// descriptor instead of undefined behaviour).
inline bool samplable(const SurfKeypoint& kp) {
  constexpr double kLimit = 1e8;  // px
  return std::isfinite(kp.x) && std::isfinite(kp.y) && std::isfinite(kp.scale) && std::isfinite(kp.orientation) &&
         kp.scale > 0.0 && std::abs(kp.x) < kLimit && std::abs(kp.y) < kLimit && kp.scale < 1e6;
}

/// Gaussian weights of the 20 x 20 descriptor samples, sample (r, c) at ((c - 9.5) s, (r - 9.5) s).
struct DescriptorWeights {
  static constexpr int kSide = kSurfDescriptorSubregions * kSurfDescriptorSamples;  // 20
  double w[kSide][kSide];
  explicit DescriptorWeights(double sigma) {
    for (int r = 0; r < kSide; ++r)
      for (int c = 0; c < kSide; ++c) {
        const double u = c - 0.5 * (kSide - 1);
        const double v = r - 0.5 * (kSide - 1);
        w[r][c] = std::exp(-(u * u + v * v) / (2.0 * sigma * sigma));
      }
  }
};

SurfDescriptor describe(const IntegralImage& ii, const SurfKeypoint& kp, const DescriptorWeights& weights,
                        bool bilinear) {
  constexpr int kSide = DescriptorWeights::kSide;
  if (!samplable(kp)) return SurfDescriptor{};
  const double s = kp.scale;
  // Bay et al. 2008, sec. 4.2: Haar side 2s (here 2k + 1 with k = round(s)).
  const int k = std::max(1, nearest(kSurfDescriptorHaarSize * s / 2.0));
  const double co = std::cos(kp.orientation);
  const double si = std::sin(kp.orientation);
  double acc[kSurfDescriptorLength] = {};
  // Sample the rotated 20 x 20 grid; rotate the upright Haar responses into the keypoint frame.
  for (int r = 0; r < kSide; ++r) {
    const double v = (r - 0.5 * (kSide - 1)) * s;
    for (int c = 0; c < kSide; ++c) {
      const double u = (c - 0.5 * (kSide - 1)) * s;
      double dx = 0.0, dy = 0.0;
      const double sx = kp.x + u * co - v * si;
      const double sy = kp.y + u * si + v * co;
      if (bilinear)
        haar_bilinear(ii, sx, sy, k, dx, dy);
      else
        haar(ii, nearest(sx), nearest(sy), k, dx, dy);
      const double w = weights.w[r][c];
      const double du = w * (dx * co + dy * si);
      const double dv = w * (-dx * si + dy * co);
      double* cell = acc + 4 * ((r / kSurfDescriptorSamples) * kSurfDescriptorSubregions + c / kSurfDescriptorSamples);
      cell[0] += du;
      cell[1] += dv;
      cell[2] += std::abs(du);
      cell[3] += std::abs(dv);
    }
  }
  // Unit length (Bay et al. 2008, sec. 4.2: invariance to contrast).
  double norm2 = 0.0;
  for (double a : acc) norm2 += a * a;
  SurfDescriptor d{};
  if (norm2 > 0.0) {
    const double inv = 1.0 / std::sqrt(norm2);
    for (int i = 0; i < kSurfDescriptorLength; ++i) d[i] = static_cast<float>(acc[i] * inv);
  }
  return d;
}

/// Sample offsets (i, j), i^2 + j^2 <= 36, of the orientation assignment with their Gaussian weights.
struct OrientationSamples {
  static constexpr int kRadius = static_cast<int>(kSurfOrientationRadius);
  struct Sample {
    int i, j;
    double weight;
  };
  std::vector<Sample> samples;
  bool bilinear = true;  // sample the Haar responses bilinearly at (x + i s, y + j s)
  OrientationSamples(double sigma, bool bilinear_samples) : bilinear(bilinear_samples) {
    for (int j = -kRadius; j <= kRadius; ++j)
      for (int i = -kRadius; i <= kRadius; ++i)
        if (i * i + j * j <= kRadius * kRadius)
          samples.push_back({i, j, std::exp(-(i * i + j * j) / (2.0 * sigma * sigma))});
  }
};

double orientation(const IntegralImage& ii, const SurfKeypoint& kp, const OrientationSamples& table) {
  struct Response {
    double angle, dx, dy;
  };
  if (!samplable(kp)) return 0.0;
  // Bay et al. 2008, sec. 4.1: radius 6s, step s, Haar side 4s (here 2k + 1 with k = round(2s)).
  const double s = kp.scale;
  const int k = std::max(1, nearest(kSurfOrientationHaarSize * s / 2.0));
  Response responses[(2 * OrientationSamples::kRadius + 1) * (2 * OrientationSamples::kRadius + 1)];
  int n = 0;
  for (const OrientationSamples::Sample& smp : table.samples) {
    double dx = 0.0, dy = 0.0;
    if (table.bilinear)
      haar_bilinear(ii, kp.x + smp.i * s, kp.y + smp.j * s, k, dx, dy);
    else
      haar(ii, nearest(kp.x + smp.i * s), nearest(kp.y + smp.j * s), k, dx, dy);
    if (dx == 0.0 && dy == 0.0) continue;
    responses[n++] = {fast_angle(dy, dx), smp.weight * dx, smp.weight * dy};
  }
  if (n == 0) return 0.0;
  // Sort by angle: a counting sort into angular buckets, then an insertion sort, which has little
  // left to do (~2 responses per bucket). The order is that of a comparison sort except among equal
  // angles (which changes the window sums below by rounding at most); std::sort's ~750 unpredictable
  // branches on ~109 responses were about a fifth of the orientation cost (0.4 of 2.4 ms for the
  // 209 keypoints of the 400 x 300 test image).
  {
    constexpr int kBuckets = 64;
    constexpr int kMaxResponses = static_cast<int>(sizeof(responses) / sizeof(responses[0]));
    int start[kBuckets + 1] = {};
    std::uint8_t bucket[kMaxResponses];
    for (int q = 0; q < n; ++q) {
      const int b = std::min(kBuckets - 1, static_cast<int>(responses[q].angle * (kBuckets / kTwoPi)));
      bucket[q] = static_cast<std::uint8_t>(b);
      ++start[b + 1];
    }
    for (int b = 0; b < kBuckets; ++b) start[b + 1] += start[b];
    Response sorted[kMaxResponses];
    for (int q = 0; q < n; ++q) sorted[start[bucket[q]]++] = responses[q];
    for (int q = 1; q < n; ++q) {
      const Response r = sorted[q];
      int j = q;
      for (; j > 0 && sorted[j - 1].angle > r.angle; --j) sorted[j] = sorted[j - 1];
      sorted[j] = r;
    }
    std::copy(sorted, sorted + n, responses);
  }

  // Exact sliding window of pi/3: the window starting at each response angle holds every response
  // with angle in [a_i, a_i + pi/3) (wrapping around 2 pi); these are all distinct windows.
  double best = -1.0, best_x = 0.0, best_y = 0.0;
  double sx = 0.0, sy = 0.0;
  int end = 0;  // responses [i, end) (indices mod n) are in the window
  for (int i = 0; i < n; ++i) {
    if (end < i + 1) {
      end = i;
      sx = sy = 0.0;
    }
    while (end < i + n) {
      const Response& r = responses[end % n];
      const double a = r.angle + (end >= n ? kTwoPi : 0.0);
      if (a - responses[i].angle >= kSurfOrientationWindow) break;
      sx += r.dx;
      sy += r.dy;
      ++end;
    }
    const double m = sx * sx + sy * sy;
    if (m > best) {
      best = m;
      best_x = sx;
      best_y = sy;
    }
    sx -= responses[i].dx;
    sy -= responses[i].dy;
  }
  double angle = std::atan2(best_y, best_x);
  if (angle < 0.0) angle += kTwoPi;
  if (angle >= kTwoPi) angle -= kTwoPi;
  return angle;
}

}  // namespace

double IntegralImage::box_sum(int x0, int y0, int x1, int y1) const {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, width - 1);
  y1 = std::min(y1, height - 1);
  if (x0 > x1 || y0 > y1) return 0.0;
  return box_unclipped(sums.data(), static_cast<std::size_t>(width) + 1, x0, y0, x1, y1);
}

double IntegralImage::box_mean(int x0, int y0, int x1, int y1, int* count) const {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, width - 1);
  y1 = std::min(y1, height - 1);
  if (x0 > x1 || y0 > y1) {
    if (count) *count = 0;
    return 0.0;
  }
  const int n = (x1 - x0 + 1) * (y1 - y0 + 1);
  if (count) *count = n;
  return box_unclipped(sums.data(), static_cast<std::size_t>(width) + 1, x0, y0, x1, y1) / n;
}

IntegralImage integral_image(const Image<std::uint8_t>& grey) { return build_integral(grey); }
IntegralImage integral_image(const Image<float>& grey) { return build_integral(grey); }

std::vector<SurfKeypoint> detect_surf_keypoints(const IntegralImage& ii, const SurfParams& params) {
  validate(params);
  std::vector<SurfKeypoint> keypoints;
  if (ii.width <= 0 || ii.height <= 0 ||
      ii.sums.size() != (static_cast<std::size_t>(ii.width) + 1) * (static_cast<std::size_t>(ii.height) + 1))
    throw std::invalid_argument("detect_surf_keypoints: integral image of " + std::to_string(ii.width) + "x" +
                                std::to_string(ii.height) + " px needs (width + 1) * (height + 1) sums, has " +
                                std::to_string(ii.sums.size()));
  const int n_layers = params.layers_per_octave;
  const float threshold = static_cast<float>(params.hessian_threshold);
  std::vector<LayerGeometry> geo(static_cast<std::size_t>(n_layers));
  std::vector<float> ring;
  std::vector<double> scratch;

  for (int octave = 0; octave < params.octaves; ++octave) {
    // Bay et al. 2008, sec. 3.3: the sampling step doubles with every octave.
    const long long step_ll = static_cast<long long>(params.initial_step) << octave;
    // Stop once not even the filter above the first interior layer fits into the image (larger
    // layers that do not fit get an empty valid range and yield nothing).
    if (step_ll > std::min(ii.width, ii.height) || filter_size(octave, 2) > std::min(ii.width, ii.height)) break;
    const int step = static_cast<int>(step_ll);
    const int cols = (ii.width - 1) / step + 1;
    const int rows = (ii.height - 1) / step + 1;
    for (int i = 0; i < n_layers; ++i) geo[static_cast<std::size_t>(i)] = layer_geometry(ii, step, filter_size(octave, i));
    const double size_step = filter_size(octave, 1) - filter_size(octave, 0);  // 6 * 2^o

    // Responses are kept for three grid rows per layer (a ring indexed by row % 3). Rows and columns
    // outside a layer's valid range are never written and never read: the candidates of layer i
    // lie one sample inside the valid range of layer i + 1, the largest (tightest) of the triple.
    ring.assign(static_cast<std::size_t>(n_layers) * 3 * cols, 0.0f);
    auto row_of = [&](int layer, int gy) {
      return ring.data() + (static_cast<std::size_t>(layer) * 3 + static_cast<std::size_t>(gy % 3)) * cols;
    };
    for (int gy = 0; gy < rows; ++gy) {
      for (int i = 0; i < n_layers; ++i) {
        const LayerGeometry& g = geo[static_cast<std::size_t>(i)];
        if (gy >= g.y_begin && gy < g.y_end) compute_row(ii, step, g, gy, row_of(i, gy), scratch);
      }
      // Rows cy - 1 .. cy + 1 are now available: search row cy of every interior layer.
      const int cy = gy - 1;
      for (int i = 1; i + 1 < n_layers; ++i) {
        const LayerGeometry& above = geo[static_cast<std::size_t>(i + 1)];
        if (cy < above.y_begin + 1 || cy >= above.y_end - 1) continue;
        const float* r[3][3];  // r[dl + 1][dy + 1]: layer i + dl, row cy + dy
        for (int dl = -1; dl <= 1; ++dl)
          for (int dy = -1; dy <= 1; ++dy) r[dl + 1][dy + 1] = row_of(i + dl, cy + dy);
        auto at = [&](int dl, int dy, int gx) { return static_cast<double>(r[dl + 1][dy + 1][gx]); };
        const int here_size = geo[static_cast<std::size_t>(i)].size;
        for (int gx = above.x_begin + 1; gx < above.x_end - 1; ++gx) {
          const float v = r[1][1][gx];
          if (!(v > threshold)) continue;
          // 3 x 3 x 3 non-maximum suppression (parallel-manipulator paper, sec. 3.1.3). Ties go to
          // the sample first in (layer, row, column) order, so a plateau yields exactly one maximum.
          bool is_max = true;
          for (int dl = -1; dl <= 1 && is_max; ++dl) {
            for (int dy = -1; dy <= 1 && is_max; ++dy) {
              for (int dx = -1; dx <= 1; ++dx) {
                if (dl == 0 && dy == 0 && dx == 0) continue;
                const float n = r[dl + 1][dy + 1][gx + dx];
                const bool after = dl > 0 || (dl == 0 && (dy > 0 || (dy == 0 && dx > 0)));
                if (after ? (n > v) : (n >= v)) {
                  is_max = false;
                  break;
                }
              }
            }
          }
          if (!is_max) continue;

          // Newton step on the 3-D quadratic in (x, y, layer) (parallel-manipulator paper, eq. 3-5;
          // Bay et al. 2008, sec. 3.4), derivatives by central differences on the sample grid.
          const double c = v;
          const double g[3] = {0.5 * (at(0, 0, gx + 1) - at(0, 0, gx - 1)), 0.5 * (at(0, 1, gx) - at(0, -1, gx)),
                               0.5 * (at(1, 0, gx) - at(-1, 0, gx))};
          const double hxx = at(0, 0, gx + 1) + at(0, 0, gx - 1) - 2.0 * c;
          const double hyy = at(0, 1, gx) + at(0, -1, gx) - 2.0 * c;
          const double hss = at(1, 0, gx) + at(-1, 0, gx) - 2.0 * c;
          const double hxy = 0.25 * (at(0, 1, gx + 1) - at(0, 1, gx - 1) - at(0, -1, gx + 1) + at(0, -1, gx - 1));
          const double hxs = 0.25 * (at(1, 0, gx + 1) - at(1, 0, gx - 1) - at(-1, 0, gx + 1) + at(-1, 0, gx - 1));
          const double hys = 0.25 * (at(1, 1, gx) - at(1, -1, gx) - at(-1, 1, gx) + at(-1, -1, gx));
          const double h[3][3] = {{hxx, hxy, hxs}, {hxy, hyy, hys}, {hxs, hys, hss}};
          const double minus_g[3] = {-g[0], -g[1], -g[2]};
          double off[3];
          if (!solve3(h, minus_g, off)) continue;
          // Keep the extremum of the fitted quadratic while it lies inside the 3 x 3 x 3 samples
          // it was fitted to (|offset| <= 1 in grid units, as OpenCV's SURF does), i.e. where it is
          // interpolated, not extrapolated. Bay et al. cite Brown and Lowe's fit without a bound;
          // OpenSURF's |offset| <= 0.5 threw away a fifth of the maxima (45 of 212 on the 400 x 300
          // test image, alike in every octave): the cross terms with scale push the fitted extremum
          // past half a sample, yet it stays accurate: the matched keypoints' position errors under
          // rotation are the same (median 0.40 px, 93 % within 3 px), while the repeatability rises
          // from 0.84 to 0.91 (rotation) and from 0.77 to 0.90 (scale 2.5).
          // Lowe's alternative (move to the neighbouring sample, fit again, up to 5 times) reached
          // only 0.86 and 0.84: the re-fits oscillate between two samples on these maxima.
          if (std::abs(off[0]) > 1.0 || std::abs(off[1]) > 1.0 || std::abs(off[2]) > 1.0) continue;

          SurfKeypoint kp;
          kp.x = (gx + off[0]) * step;
          kp.y = (cy + off[1]) * step;
          kp.size = here_size + off[2] * size_step;
          kp.scale = kSurfBaseFilterScale * kp.size / kSurfBaseFilterSize;
          kp.response = c + 0.5 * (g[0] * off[0] + g[1] * off[1] + g[2] * off[2]);
          // Parallel-manipulator paper, eq. 5 and sec. 3.1.4: the interpolated response must pass the
          // threshold too (theirs is 0.03 on normalised intensities; ours is hessian_threshold).
          if (!(kp.response > params.hessian_threshold)) continue;
          kp.laplacian = laplacian_sign(ii, gx * step, cy * step, here_size);
          kp.octave = octave;
          kp.layer = i;
          keypoints.push_back(kp);
        }
      }
    }
  }

  if (!params.upright) {
    const OrientationSamples table(params.orientation_sigma, params.orientation_bilinear);
    for (SurfKeypoint& kp : keypoints) kp.orientation = orientation(ii, kp, table);
  }
  return keypoints;
}

double surf_orientation(const IntegralImage& ii, const SurfKeypoint& kp, const SurfParams& params) {
  validate(params);
  return orientation(ii, kp, OrientationSamples(params.orientation_sigma, params.orientation_bilinear));
}

SurfDescriptor compute_surf_descriptor(const IntegralImage& ii, const SurfKeypoint& keypoint,
                                       const SurfParams& params) {
  validate(params);
  return describe(ii, keypoint, DescriptorWeights(params.descriptor_sigma), params.descriptor_bilinear);
}

std::vector<SurfDescriptor> compute_surf_descriptors(const IntegralImage& ii, const std::vector<SurfKeypoint>& keypoints,
                                                     const SurfParams& params) {
  validate(params);
  const DescriptorWeights weights(params.descriptor_sigma);
  std::vector<SurfDescriptor> out;
  out.reserve(keypoints.size());
  for (const SurfKeypoint& kp : keypoints) out.push_back(describe(ii, kp, weights, params.descriptor_bilinear));
  return out;
}

SurfFeatures detect_and_describe_surf(const Image<std::uint8_t>& grey, const SurfParams& params) {
  validate(params);
  const IntegralImage ii = integral_image(grey);
  SurfFeatures f;
  f.keypoints = detect_surf_keypoints(ii, params);
  f.descriptors = compute_surf_descriptors(ii, f.keypoints, params);
  return f;
}

SurfFeatures detect_and_describe_surf(const Image<float>& grey, const SurfParams& params) {
  validate(params);
  const IntegralImage ii = integral_image(grey);
  SurfFeatures f;
  f.keypoints = detect_surf_keypoints(ii, params);
  f.descriptors = compute_surf_descriptors(ii, f.keypoints, params);
  return f;
}

std::vector<SurfMatch> match_surf(const SurfFeatures& query, const SurfFeatures& train, const SurfMatchParams& params) {
  if (query.keypoints.size() != query.descriptors.size() || train.keypoints.size() != train.descriptors.size())
    throw std::invalid_argument("match_surf: keypoints and descriptors differ in number");
  std::vector<SurfMatch> matches;
  const double inf = std::numeric_limits<double>::infinity();
  for (std::size_t q = 0; q < query.descriptors.size(); ++q) {
    const SurfDescriptor& a = query.descriptors[q];
    double best = inf, second = inf;
    int best_index = -1;
    for (std::size_t t = 0; t < train.descriptors.size(); ++t) {
      if (params.same_laplacian_only && train.keypoints[t].laplacian != query.keypoints[q].laplacian) continue;
      const SurfDescriptor& b = train.descriptors[t];
      double d2 = 0.0;
      for (int i = 0; i < kSurfDescriptorLength; ++i) {
        const double e = static_cast<double>(a[i]) - b[i];
        d2 += e * e;
      }
      if (d2 < best) {
        second = best;
        best = d2;
        best_index = static_cast<int>(t);
      } else if (d2 < second) {
        second = d2;
      }
    }
    if (best_index < 0) continue;
    const double d1 = std::sqrt(best);
    const double d2 = std::sqrt(second);
    if (!(d1 < params.max_ratio * d2)) continue;
    matches.push_back({static_cast<int>(q), best_index, d1, d2});
  }
  return matches;
}

}  // namespace twinrig::perception
