#include "twinrig/perception/homography.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "twinrig/perception/random.hpp"

namespace twinrig::perception {

Eigen::Vector2d apply_homography(const Eigen::Matrix3d& h, const Eigen::Vector2d& p) {
  const Eigen::Vector3d x = h * p.homogeneous();
  return x.hnormalized();
}

double symmetric_transfer_error(const Eigen::Matrix3d& h, const Eigen::Matrix3d& h_inverse, const Eigen::Vector2d& p,
                                const Eigen::Vector2d& q) {
  return (q - apply_homography(h, p)).squaredNorm() + (p - apply_homography(h_inverse, q)).squaredNorm();
}

namespace {

// Hartley's normalisation: centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d normalisation(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  double mean = 0;
  for (const auto& p : pts) mean += (p - c).norm();
  mean /= static_cast<double>(pts.size());
  const double s = mean > 1e-12 ? std::sqrt(2.0) / mean : 1.0;
  Eigen::Matrix3d t;
  t << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return t;
}

}  // namespace

Eigen::Matrix3d homography_dlt(const std::vector<Eigen::Vector2d>& src, const std::vector<Eigen::Vector2d>& dst) {
  if (src.size() != dst.size() || src.size() < 4)
    throw std::invalid_argument("homography_dlt: need at least 4 correspondences of equal count, got " +
                                std::to_string(src.size()) + " and " + std::to_string(dst.size()));
  const Eigen::Matrix3d t1 = normalisation(src), t2 = normalisation(dst);
  // The null vector of the 2n x 9 system A h = 0 as the eigenvector of the 9 x 9 normal matrix A^T A with
  // the smallest eigenvalue: after the normalisation well conditioned, and a fixed-size problem whatever n
  // is (RANSAC solves one per sample).
  Eigen::Matrix<double, 9, 9> ata = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    const Eigen::Vector3d p = t1 * src[i].homogeneous(), q = t2 * dst[i].homogeneous();
    // q x (H p) = 0: two independent rows per correspondence.
    Eigen::Matrix<double, 1, 9> r0, r1;
    r0 << 0, 0, 0, -q.z() * p.transpose(), q.y() * p.transpose();
    r1 << q.z() * p.transpose(), 0, 0, 0, -q.x() * p.transpose();
    ata.noalias() += r0.transpose() * r0 + r1.transpose() * r1;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(ata);
  const Eigen::Matrix<double, 9, 1> v = eig.eigenvectors().col(0);
  Eigen::Matrix3d hn;
  hn << v(0), v(1), v(2), v(3), v(4), v(5), v(6), v(7), v(8);
  Eigen::Matrix3d h = t2.inverse() * hn * t1;
  if (std::abs(h(2, 2)) > 1e-12 * h.norm()) h /= h(2, 2);
  else h /= h.norm();
  return h;
}

bool degenerate_sample(const std::array<Eigen::Vector2d, 4>& pts, double sine_tolerance) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = j + 1; k < 4; ++k) {
        if (j == i || k == i) continue;
        const Eigen::Vector2d u = pts[j] - pts[i], w = pts[k] - pts[i];
        const double lu = u.norm(), lw = w.norm();
        if (lu < 1e-12 || lw < 1e-12) return true;  // repeated point
        if (std::abs(u.x() * w.y() - u.y() * w.x()) <= sine_tolerance * lu * lw) return true;
      }
  return false;
}

HomographyFit ransac_homography(const std::vector<Eigen::Vector2d>& src, const std::vector<Eigen::Vector2d>& dst,
                                const HomographyRansacParams& p) {
  if (src.size() != dst.size() || src.size() < 4)
    throw std::invalid_argument("ransac_homography: need at least 4 correspondences of equal count, got " +
                                std::to_string(src.size()) + " and " + std::to_string(dst.size()));
  if (!(p.threshold_px > 0) || !(p.confidence > 0 && p.confidence < 1) || p.max_iterations < 1 || !(p.collinear_sine >= 0) ||
      p.refit_rounds < 0)
    throw std::invalid_argument(
        "ransac_homography: threshold > 0, confidence in (0, 1), max_iterations >= 1, collinear_sine >= 0, "
        "refit_rounds >= 0");
  const int n = static_cast<int>(src.size());
  const double limit = 2.0 * p.threshold_px * p.threshold_px;
  SplitMix64 rng(p.seed);

  // Inliers of a model (none when it is singular) and the sum of their errors, which breaks ties between
  // models with as many inliers (the tighter fit wins) so the result depends less on the sample order.
  const auto score = [&](const Eigen::Matrix3d& h, std::vector<std::uint8_t>& in, double& error_sum) {
    in.assign(n, 0);
    error_sum = 0.0;
    Eigen::FullPivLU<Eigen::Matrix3d> lu(h);
    if (!lu.isInvertible()) return 0;
    const Eigen::Matrix3d hi = lu.inverse();
    int count = 0;
    for (int i = 0; i < n; ++i) {
      const double e = symmetric_transfer_error(h, hi, src[i], dst[i]);
      if (e <= limit) in[i] = 1, ++count, error_sum += e;
    }
    return count;
  };
  const auto better = [](int count, double error, int best_count, double best_error) {
    return count > best_count || (count == best_count && error < best_error);
  };

  HomographyFit fit;
  std::vector<std::uint8_t> in;
  int best = 0;
  double best_error = 0.0, error = 0.0;
  Eigen::Matrix3d best_h = Eigen::Matrix3d::Identity();
  long long needed = p.max_iterations;
  while (fit.iterations < std::min<long long>(needed, p.max_iterations)) {
    ++fit.iterations;
    std::array<int, 4> idx{};
    for (int k = 0; k < 4; ++k) {
      int c;
      do c = static_cast<int>(rng.below(static_cast<std::uint64_t>(n)));
      while (std::find(idx.begin(), idx.begin() + k, c) != idx.begin() + k);
      idx[k] = c;
    }
    const std::array<Eigen::Vector2d, 4> a = {src[idx[0]], src[idx[1]], src[idx[2]], src[idx[3]]};
    const std::array<Eigen::Vector2d, 4> b = {dst[idx[0]], dst[idx[1]], dst[idx[2]], dst[idx[3]]};
    if (degenerate_sample(a, p.collinear_sine) || degenerate_sample(b, p.collinear_sine)) {
      ++fit.degenerate_samples;
      continue;
    }
    const Eigen::Matrix3d h = homography_dlt({a.begin(), a.end()}, {b.begin(), b.end()});
    const int count = score(h, in, error);
    if (better(count, error, best, best_error)) {
      const bool more = count > best;
      best = count;
      best_error = error;
      best_h = h;
      // Adaptive count: samples needed for an all-inlier draw with the given confidence.
      if (more) {
        const double w = static_cast<double>(count) / n;
        const double all_in = std::pow(w, 4);
        needed = all_in >= 1.0 ? fit.iterations
                               : static_cast<long long>(std::ceil(std::log(1 - p.confidence) / std::log(1 - all_in)));
      }
    }
  }
  if (best < 4) return fit;
  // Re-fit on every inlier of the best model, then on the re-fit's inliers, until the inlier set stops
  // changing (a few rounds): the first re-fit's inliers still depend on which sample won.
  fit.ok = true;
  fit.h = best_h;
  score(best_h, fit.inliers, error);
  fit.inlier_count = best;
  for (int round = 0; round < p.refit_rounds; ++round) {
    std::vector<Eigen::Vector2d> s, d;
    for (int i = 0; i < n; ++i)
      if (fit.inliers[i]) s.push_back(src[i]), d.push_back(dst[i]);
    const Eigen::Matrix3d refit = homography_dlt(s, d);
    std::vector<std::uint8_t> refit_in;
    double refit_error = 0.0;
    const int refit_count = score(refit, refit_in, refit_error);
    if (refit_count < fit.inlier_count) break;  // the re-fit lost support: keep the model it came from
    const bool same = refit_in == fit.inliers;
    fit.h = refit;
    fit.inliers = std::move(refit_in);
    fit.inlier_count = refit_count;
    if (same) break;
  }
  return fit;
}

Eigen::Vector2d projected_centre(const Eigen::Matrix3d& h, const std::array<Eigen::Vector2d, 4>& corners) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : corners) c += apply_homography(h, p);
  return c / 4.0;
}

}  // namespace twinrig::perception
