#include "twinrig/perception/hand_eye.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "twinrig/perception/raw_depth.hpp"

namespace twinrig::perception {
namespace {

// Metric depth of pixel index i whatever the frame's format (raw codes through eq. 14); 0 = none.
double depth_at(const RgbdFrame& frame, std::size_t i) {
  if (frame.depth_format == DepthFormat::kMetres) return frame.depth_m.data[i];
  return raw_code_to_metres(frame.depth_raw.data[i]);
}

int frame_width(const RgbdFrame& f) { return f.depth_format == DepthFormat::kMetres ? f.depth_m.width : f.depth_raw.width; }
int frame_height(const RgbdFrame& f) { return f.depth_format == DepthFormat::kMetres ? f.depth_m.height : f.depth_raw.height; }

double median(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

std::optional<MarkerDetection> find_red_marker(const ColourImage& colour, const RedMarkerParams& p) {
  const int w = colour.width, h = colour.height;
  std::vector<std::uint8_t> red(static_cast<std::size_t>(w) * h, 0);
  for (int i = 0; i < w * h; ++i) {
    const double r = colour.data[3 * i], g = colour.data[3 * i + 1], b = colour.data[3 * i + 2];
    red[i] = r >= p.min_red && r > p.dominance * g && r > p.dominance * b;
  }
  // Connected components (4-neighbourhood) by flood fill; keep the largest.
  std::vector<int> label(red.size(), 0), stack, best;
  int next = 0;
  for (int start = 0; start < w * h; ++start) {
    if (!red[start] || label[start]) continue;
    std::vector<int> component;
    stack.assign(1, start);
    label[start] = ++next;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      component.push_back(i);
      const int u = i % w, v = i / w;
      const int neighbours[4] = {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1, v + 1 < h ? i + w : -1};
      for (int n : neighbours)
        if (n >= 0 && red[n] && !label[n]) label[n] = next, stack.push_back(n);
    }
    if (component.size() > best.size()) best.swap(component);
  }
  if (static_cast<int>(best.size()) < p.min_area_px) return std::nullopt;
  MarkerDetection m;
  m.area_px = static_cast<int>(best.size());
  for (int i : best) m.centre_px += Eigen::Vector2d(i % w, i / w);
  m.centre_px /= m.area_px;
  std::sort(best.begin(), best.end());
  m.pixels = std::move(best);
  return m;
}

std::optional<Eigen::Vector3d> marker_position_camera(const RgbdFrame& frame, const MarkerDetection& marker,
                                                      const MarkerDepthParams& p) {
  std::vector<double> z;
  z.reserve(marker.pixels.size());
  for (int i : marker.pixels) {
    const double d = depth_at(frame, static_cast<std::size_t>(i));
    if (d > 0) z.push_back(d);
  }
  if (z.empty() || z.size() < p.min_valid_fraction * marker.pixels.size()) return std::nullopt;
  const double z_median = median(z);
  if (p.marker_radius_m > 0) {
    const double disc_px = M_PI * std::pow(std::sqrt(frame.intrinsics.fx * frame.intrinsics.fy) * p.marker_radius_m / z_median, 2);
    if (marker.area_px < p.min_visible_fraction * disc_px) return std::nullopt;
  }
  // Eq. 15 at the centroid, then from the sphere's median surface depth to its centre along the ray.
  const Eigen::Vector3d surface = frame.intrinsics.back_project(marker.centre_px.x(), marker.centre_px.y(), z_median);
  return surface + (p.marker_radius_m / std::sqrt(2.0)) * surface.normalized();
}

std::optional<Eigen::Vector3d> point_from_depth(const RgbdFrame& frame, const Eigen::Vector2d& pixel, int radius_px) {
  const int w = frame_width(frame), h = frame_height(frame);
  const int u0 = static_cast<int>(std::lround(pixel.x())), v0 = static_cast<int>(std::lround(pixel.y()));
  std::vector<double> z;
  for (int v = std::max(0, v0 - radius_px); v <= std::min(h - 1, v0 + radius_px); ++v)
    for (int u = std::max(0, u0 - radius_px); u <= std::min(w - 1, u0 + radius_px); ++u) {
      if ((u - u0) * (u - u0) + (v - v0) * (v - v0) > radius_px * radius_px) continue;
      const double d = depth_at(frame, static_cast<std::size_t>(v) * w + u);
      if (d > 0) z.push_back(d);
    }
  if (z.empty()) return std::nullopt;
  return frame.intrinsics.back_project(pixel.x(), pixel.y(), median(z));
}

HandEyeFit fit_hand_eye(const std::vector<Eigen::Vector3d>& cam, const std::vector<Eigen::Vector3d>& ee,
                        HandEyeMethod method) {
  if (cam.size() != ee.size()) throw std::invalid_argument("fit_hand_eye: camera and manipulator point counts differ");
  const int n = static_cast<int>(cam.size());
  if (n < 4) throw std::invalid_argument("fit_hand_eye: needs at least 4 point pairs, got " + std::to_string(n));
  // The pairs must span 3-D: a planar set leaves the matrix's out-of-plane column free.
  Eigen::MatrixXd centred(3, n);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : cam) mean += p;
  mean /= n;
  for (int i = 0; i < n; ++i) centred.col(i) = cam[i] - mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> spread(centred);
  const Eigen::Vector3d sv = spread.singularValues();
  if (sv[2] < 1e-6 * std::max(sv[0], 1e-12) || sv[2] < 1e-6)
    throw std::invalid_argument("fit_hand_eye: the camera points lie on a plane or a line; move the end effector in 3-D");

  HandEyeFit fit;
  fit.pairs = n;
  if (method == HandEyeMethod::kLeastSquares) {
    // Eq. 17 for every pair: [x y z 1] h_r = X_r for each row r of H; the three rows share the
    // design matrix, solved in one least-squares step (the paper's pseudo-inverse).
    Eigen::MatrixXd a(n, 4), b(n, 3);
    for (int i = 0; i < n; ++i) {
      a.row(i) << cam[i].transpose(), 1.0;
      b.row(i) = ee[i].transpose();
    }
    const Eigen::MatrixXd rows = a.colPivHouseholderQr().solve(b);  // 4 x 3
    fit.camera_to_manipulator.topRows(3) = rows.transpose();
  } else {
    Eigen::MatrixXd src(3, n), dst(3, n);
    for (int i = 0; i < n; ++i) src.col(i) = cam[i], dst.col(i) = ee[i];
    fit.camera_to_manipulator = Eigen::umeyama(src, dst, false);
  }
  double sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double e = (camera_to_manipulator(fit, cam[i]) - ee[i]).norm();
    sum2 += e * e;
    fit.max_residual_m = std::max(fit.max_residual_m, e);
  }
  fit.rms_residual_m = std::sqrt(sum2 / n);
  return fit;
}

Eigen::Vector3d camera_to_manipulator(const HandEyeFit& fit, const Eigen::Vector3d& p) {
  return fit.camera_to_manipulator.topLeftCorner<3, 3>() * p + fit.camera_to_manipulator.topRightCorner<3, 1>();
}

}  // namespace twinrig::perception
