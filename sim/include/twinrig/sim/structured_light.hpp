#pragma once
// Structured-light depth sensor model (Kinect v1 / Xtion class), applied to an ideal rendered depth
// image. Figures and sources in FACTS.md sec. 2.
#include <cstdint>

#include "twinrig/perception/camera_intrinsics.hpp"
#include "twinrig/perception/image.hpp"

namespace twinrig::sim {

/// Every effect can be switched off; with all off the output equals the ideal depth.
struct StructuredLightConfig {
  double baseline_m = 0.075;        ///< projector offset along the camera's +x axis (signed), metres
  /// Disparity d = f_ir b / z in steps of `disparity_step_px`; with raw codes out, the nearest code
  /// instead (a raw-code device's code is its disparity measurement: quantising twice skips codes).
  bool quantise_disparity = true;
  double disparity_step_px = 0.125; ///< Khoshelham & Elberink 2012: 1/8 pixel
  /// Focal length (px) of the infrared camera in which the device measures disparity; the depth it
  /// then registers to the colour camera keeps the infrared camera's steps z^2 / (f_ir b / step).
  /// 0: the colour camera's fx (a device whose depth camera is the colour camera).
  double ir_focal_px = 0.0;
  bool axial_noise = true;          ///< sigma_z(z, theta) = s0 + s2 (z - zv)^2 + si / sqrt(z) theta^2 / (pi/2 - theta)^2
  // Its coefficients; defaults: Nguyen, Izadi, Lovell 2012 (a Kinect v1). `twinrig calibrate camera` fits s0, s2.
  double axial_sigma_m = 0.0012;        ///< s0, metres
  double axial_quadratic_per_m = 0.0019;  ///< s2, 1 / metre
  double axial_vertex_m = 0.4;          ///< zv, metres
  double axial_incidence_m = 0.0001;    ///< si, metres x sqrt(metre)
  bool lateral_noise = true;        ///< sigma_L(theta) = l0 + li theta / (pi/2 - theta) pixels (Nguyen 2012's form)
  double lateral_sigma_px = 0.8;      ///< l0, pixels (Nguyen 2012)
  double lateral_incidence_px = 0.035;  ///< li, pixels (Nguyen 2012)
  /// Flickering holes: the device loses some pixels' readings in some frames (where the pattern's return is
  /// weak). A share flicker_fraction + flicker_quadratic z^2 (at most 1) of the pixels at depth z flicker
  /// (which ones: a draw per pixel fixed in time), each losing its reading in a frame with probability
  /// flicker_dropout. None at the defaults; `twinrig calibrate camera` fits all three.
  double flicker_fraction = 0.0;
  double flicker_quadratic_per_m2 = 0.0;  ///< 1 / m^2
  double flicker_dropout = 0.5;
  bool grazing_holes = true;        ///< no depth beyond `max_incidence_deg`
  double max_incidence_deg = 82.0;  ///< ICL-NUIM's limit
  bool shadows = true;              ///< no depth where the projector cannot see the surface
  bool range_limits = true;         ///< no depth outside [min_range_m, max_range_m]
  double min_range_m = 0.5;
  double max_range_m = 4.0;
};

/// Axial (depth) noise standard deviation, metres, at depth z (m) and incidence theta (rad) with the
/// configuration's coefficients; the defaults give Nguyen 2012's
/// 0.0012 + 0.0019 (z - 0.4)^2 + 0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2.
double axial_noise_sigma(double z, double theta, const StructuredLightConfig& config = {});
/// Lateral noise standard deviation in pixels with the configuration's coefficients; the defaults give
/// Nguyen 2012's 0.8 + 0.035 theta / (pi/2 - theta).
double lateral_noise_sigma_px(double theta, const StructuredLightConfig& config = {});

/// Applies the sensor model to `ideal` (metres, 0 = nothing) into `out` (same size). Random draws
/// come from a counter-based generator keyed by (seed, frame, pixel): the result depends on nothing
/// else, so it is reproducible and independent of evaluation order. With `raw`, the same depths are
/// also written there as 11-bit codes (`metres_to_raw_code` of each), in the same pass.
void apply_structured_light(const StructuredLightConfig& config, const perception::CameraIntrinsics& k,
                            const perception::DepthImage& ideal, std::uint64_t seed, std::int64_t frame,
                            perception::DepthImage& out, perception::RawDepthImage* raw = nullptr);

/// The device's 11-bit code for a depth: the inverse of the parallel-manipulator paper's eq. 14
/// (the code whose eq. 14 depth is nearest to z). 0 or a depth outside the codes' span gives
/// perception::kRawNoReading.
std::uint16_t metres_to_raw_code(double z);
/// The depth span (metres) covered by codes on which eq. 14 is monotonic.
double raw_code_min_depth();
double raw_code_max_depth();

/// Standard normal draw number `stream` for counter (seed, a, b); deterministic and stateless.
double counter_normal(std::uint64_t seed, std::uint64_t a, std::uint64_t b, unsigned stream);
/// Uniform draw in [0, 1) for counter (seed, a, b, stream).
double counter_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b, unsigned stream);

}  // namespace twinrig::sim
