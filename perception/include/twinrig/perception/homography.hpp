#pragma once
// Plane-to-image homographies for card localisation (parallel-manipulator paper, sec. 3.2): the
// normalised DLT, RANSAC over 4-point samples with collinear samples rejected, the symmetric transfer
// error, an adaptive iteration count, and the best model re-fitted on all its inliers. Points are 2-D
// pixels (or card-template pixels), x right, y down. No OpenCV in this header or its source.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

namespace twinrig::perception {

/// x' ~ H x for homogeneous pixels; the returned point is (H x) dehomogenised.
Eigen::Vector2d apply_homography(const Eigen::Matrix3d& h, const Eigen::Vector2d& p);

/// Symmetric transfer error of one correspondence (px^2): |q - H p|^2 + |p - H^-1 q|^2.
double symmetric_transfer_error(const Eigen::Matrix3d& h, const Eigen::Matrix3d& h_inverse, const Eigen::Vector2d& p,
                                const Eigen::Vector2d& q);

/// Normalised DLT (Hartley): both point sets moved to their centroid and scaled to a mean distance of
/// sqrt(2), the 2n x 9 system solved by SVD, the normalisation undone; H is scaled so H(2, 2) = 1 when
/// it is not near 0 (else to unit Frobenius norm).
/// @throws std::invalid_argument for fewer than 4 correspondences or sizes that differ.
Eigen::Matrix3d homography_dlt(const std::vector<Eigen::Vector2d>& src, const std::vector<Eigen::Vector2d>& dst);

/// True if any three of the four points are collinear within `sine_tolerance` (the sine of the angle
/// they make at each vertex): such a sample does not determine a homography.
bool degenerate_sample(const std::array<Eigen::Vector2d, 4>& points, double sine_tolerance);

struct HomographyRansacParams {
  /// A correspondence is an inlier when its symmetric transfer error is at most 2 threshold^2 (each
  /// of the two distances about `threshold_px`). 3 px as OpenCV's default reprojection threshold.
  double threshold_px = 3.0;
  /// Probability of drawing at least one all-inlier sample: N = log(1 - p) / log(1 - w^4), w the best
  /// inlier ratio so far (the paper's adaptive count).
  double confidence = 0.995;
  int max_iterations = 5000;            ///< cap on samples drawn (degenerate ones included)
  double collinear_sine = 0.01;         ///< see degenerate_sample (about 0.6 degrees)
  std::uint64_t seed = 1;               ///< the sampler's seed: same input and seed, same result
  /// Re-fits on all inliers after sampling: each round fits the current inliers and takes the new model's
  /// inliers, until they stop changing or a re-fit would lose inliers (1: the paper's single re-fit).
  int refit_rounds = 10;
};

struct HomographyFit {
  bool ok = false;                      ///< a model with at least 4 inliers was found
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();  ///< re-fitted on the inliers (see refit_rounds)
  std::vector<std::uint8_t> inliers;    ///< per correspondence, under the final model
  int inlier_count = 0;
  int iterations = 0;                   ///< samples drawn
  int degenerate_samples = 0;           ///< of them, rejected as collinear
};

/// RANSAC homography from `src` to `dst` (same size, >= 4). Deterministic for a given seed.
/// @throws std::invalid_argument on mismatched sizes or out-of-range parameters.
HomographyFit ransac_homography(const std::vector<Eigen::Vector2d>& src, const std::vector<Eigen::Vector2d>& dst,
                                const HomographyRansacParams& params = {});

/// The card centre of sec. 3.2: the mean of its four template corners mapped by H.
Eigen::Vector2d projected_centre(const Eigen::Matrix3d& h, const std::array<Eigen::Vector2d, 4>& corners);

}  // namespace twinrig::perception
