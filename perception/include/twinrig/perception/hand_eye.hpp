#pragma once
// Parallel-manipulator paper, sec. 5.2-5.3: a red marker on the end effector seen by the depth
// camera, its 3-D position from the raw depth (eq. 14) and the intrinsics (eq. 15), and the
// hand-eye matrix H (camera -> manipulator frame) of eq. 16-18 by least squares over several poses.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "twinrig/perception/rgbd_frame.hpp"

namespace twinrig::perception {

/// Which pixels are the red marker: red dominates both other channels by `dominance` (r > dominance
/// * g and r > dominance * b) and is at least `min_red` bright. Connected components smaller than
/// `min_area_px` are noise; the largest remaining one is the marker.
struct RedMarkerParams {
  double dominance = 2.0;
  int min_red = 60;
  int min_area_px = 12;
};

/// The marker in one colour image: centroid (pixels, column u and row v) and area.
struct MarkerDetection {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  int area_px = 0;
  std::vector<int> pixels;  ///< row-major indices v * width + u of the marker's pixels
};

/// Finds the marker; nullopt when no component is large enough.
std::optional<MarkerDetection> find_red_marker(const ColourImage& colour, const RedMarkerParams& params = {});

/// How a marker's depth is read. The marker is a sphere of `marker_radius_m` whose centre is the
/// point wanted. Over the visible disc of a sphere seen head on, z = d - sqrt(r^2 - rho^2) with rho^2
/// uniform, so the median depth is r / sqrt(2) in front of the centre depth d; that is added back.
struct MarkerDepthParams {
  double marker_radius_m = 0.0;  ///< 0: a flat marker, the surface point itself
  double min_valid_fraction = 0.3;  ///< fewer marker pixels with a depth reading -> no position
  /// With a sphere: fewer pixels than this share of the disc a whole sphere makes at the measured depth
  /// (pi (f r / z)^2) -> partly hidden, no position (its centroid would be off the sphere's centre).
  double min_visible_fraction = 0.7;
};

/// Camera-frame position (metres, OpenCV axes) of a detected marker: the median depth of its pixels
/// (raw codes by eq. 14 when the frame is raw) and the centroid back-projected by eq. 15.
std::optional<Eigen::Vector3d> marker_position_camera(const RgbdFrame& frame, const MarkerDetection& marker,
                                                      const MarkerDepthParams& params = {});

/// Camera-frame point (metres) at pixel (u, v) from the median depth of the valid pixels within
/// `radius_px` (eq. 14 for raw frames, eq. 15 with the frame's intrinsics); nullopt without readings.
std::optional<Eigen::Vector3d> point_from_depth(const RgbdFrame& frame, const Eigen::Vector2d& pixel, int radius_px);

/// How H is estimated from the point pairs.
enum class HandEyeMethod {
  kLeastSquares,  ///< the paper's: all 12 entries of eq. 17 free, linear least squares (pseudo-inverse)
  kRigid,         ///< rotation constrained orthonormal (Umeyama / Kabsch), translation free
};

/// The hand-eye fit: H maps camera-frame points to the manipulator frame (eq. 16, P_ee = H P_cam).
struct HandEyeFit {
  Eigen::Matrix4d camera_to_manipulator = Eigen::Matrix4d::Identity();
  double rms_residual_m = 0.0;   ///< |H P_cam - P_ee| over the calibration pairs
  double max_residual_m = 0.0;
  int pairs = 0;
};

/// Fits H from pairs (camera point, manipulator-frame point), metres. Needs at least 4 pairs not on
/// one plane. @throws std::invalid_argument on fewer pairs, mismatched sizes or a degenerate set.
HandEyeFit fit_hand_eye(const std::vector<Eigen::Vector3d>& camera_points,
                        const std::vector<Eigen::Vector3d>& manipulator_points,
                        HandEyeMethod method = HandEyeMethod::kLeastSquares);

/// H applied to a camera-frame point.
Eigen::Vector3d camera_to_manipulator(const HandEyeFit& fit, const Eigen::Vector3d& p_camera);

}  // namespace twinrig::perception
