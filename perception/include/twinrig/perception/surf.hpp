#pragma once
// SURF: Speeded-Up Robust Features, written from the description of Bay, Ess, Tuytelaars and
// Van Gool, "SURF: Speeded Up Robust Features", CVIU 110(3), 2008 ("Bay et al. 2008") and the
// parallel-manipulator paper, sec. 3.1 (Fast-Hessian detector, integral image, scale space,
// 3-D quadratic localisation) and sec. 3.2 (nearest-neighbour matching in the 64-D descriptor space).
// Debian's OpenCV is built without the non-free SURF, so the project has its own.
//
// Frames and units. Every position is in the project's pixel frame: x = column to the right,
// y = row downwards, the centre of the top-left pixel is (0, 0), so pixel centres sit at integer
// coordinates; units are pixels. Angles are radians in [0, 2 pi), measured from the +x axis towards
// +y, i.e. clockwise as seen on screen (the same sense as cv::KeyPoint::angle, which is in degrees).
// Rotating an image by R(alpha) = [cos a, -sin a; sin a, cos a] (cv::getRotationMatrix2D with
// angle -alpha in degrees) therefore turns a keypoint's orientation theta into theta + alpha.
// Intensities are taken as they come: an 8-bit image on 0..255, a float image in whatever scale the
// caller uses; the Hessian threshold is in the same (squared) intensity units (see SurfParams).
//
// Pipeline: integral_image -> detect_surf_keypoints (Fast-Hessian + orientation) ->
// compute_surf_descriptors -> match_surf; detect_and_describe_surf runs the first three.
// No OpenCV in this header.
#include <array>
#include <cstdint>
#include <numbers>
#include <vector>

#include "twinrig/perception/image.hpp"

namespace twinrig::perception {

/// Bay et al. 2008, sec. 3.2 / parallel-manipulator paper, eq. 2: det(H_approx) = Dxx Dyy - (w Dxy)^2
/// with the relative weight w = 0.9 of the box-filter responses.
inline constexpr double kSurfHessianDxyWeight = 0.9;
/// Bay et al. 2008, sec. 3.3: the 9 x 9 box filters approximate Gaussian second derivatives with
/// sigma = 1.2, so a filter of side L has scale s = 1.2 L / 9 (px).
inline constexpr double kSurfBaseFilterSize = 9.0;
inline constexpr double kSurfBaseFilterScale = 1.2;
/// Bay et al. 2008, sec. 3.3: four filter sizes (layers) per octave.
inline constexpr int kSurfLayersPerOctave = 4;
/// Number of octaves searched by default (the parallel-manipulator paper, fig. 4, shows four; OpenCV's
/// default is also 4). Octaves whose filters do not fit into the image yield nothing.
inline constexpr int kSurfOctaves = 4;
/// Default threshold on det(H_approx) in (intensity units)^2 for intensities on 0..255. Bay et al.
/// give no number in these units; 100 is OpenCV's SURF default (hessianThreshold), whose responses
/// are normalised the same way (box sums divided by the filter area L^2, 8-bit intensities). For a
/// float image on 0..1 the equivalent is 100 / 255^2 ~ 1.5e-3.
inline constexpr double kSurfHessianThreshold = 100.0;
/// Default sampling step (px) of the first octave. Bay et al. 2008, sec. 3.3, double the sampling
/// interval with every octave; OpenSURF starts at 2, OpenCV at 1. We default to 1: the detector
/// takes about 4x as long as with step 2 (~3 ms instead of ~1 ms on 400 x 300 px), but in the
/// tests the rotation repeatability is 0.91 (worst angle 0.87) instead of 0.89 (0.82), the scale
/// repeatability 0.90..0.96 instead of 0.88..0.90, with better orientations (worst share within
/// 15 degrees 0.82 instead of 0.77).
inline constexpr int kSurfInitialStep = 1;
/// Bay et al. 2008, sec. 4.1: orientation from Haar responses of side 4s at sample points spaced s
/// within a radius of 6s around the keypoint, weighted by a Gaussian of sigma 2s, summed in a
/// sliding window of pi/3. (OpenSURF and OpenCV use sigma 2.5s.)
inline constexpr double kSurfOrientationRadius = 6.0;        // in units of s
inline constexpr double kSurfOrientationHaarSize = 4.0;      // in units of s
inline constexpr double kSurfOrientationSigma = 2.0;         // in units of s
inline constexpr double kSurfOrientationWindow = std::numbers::pi / 3.0;  // rad
/// Bay et al. 2008, sec. 4.2: a square window of side 20s oriented with the keypoint, split into
/// 4 x 4 subregions of 5 x 5 samples each, Haar responses of side 2s weighted by a Gaussian of sigma
/// 3.3s centred on the keypoint; each subregion gives (sum dx, sum dy, sum |dx|, sum |dy|).
inline constexpr double kSurfDescriptorWindow = 20.0;        // in units of s
inline constexpr int kSurfDescriptorSubregions = 4;          // per side
inline constexpr int kSurfDescriptorSamples = 5;             // per subregion side
inline constexpr double kSurfDescriptorHaarSize = 2.0;       // in units of s
inline constexpr double kSurfDescriptorSigma = 3.3;          // in units of s
/// Length of the SURF descriptor: 4 x 4 subregions x 4 values (Bay et al. 2008, sec. 4.2).
inline constexpr int kSurfDescriptorLength = 64;
/// Default nearest-neighbour distance ratio for matching. A project choice: the papers match by the
/// nearest neighbour and give no ratio; Lowe (IJCV 2004, sec. 7.1) rejects ratios above 0.8. With 0.7
/// at least 95 % of the matches under rotation are correct in tests/perception/test_surf.cpp (0.8
/// keeps ~20 % more matches, of which ~90 % are correct at the worst angle).
inline constexpr double kSurfMatchRatio = 0.7;

/// Summed-area table of a single-channel image (Bay et al. 2008, sec. 3.1; parallel-manipulator paper,
/// sec. 3.1.1). `sums` has (width + 1) x (height + 1) entries, row-major with stride width + 1:
/// sums[v * (width + 1) + u] is the sum of all pixels with column < u and row < v (a zero first row
/// and column). Accumulated in double: exact for 8-bit images as long as 255 * width * height < 2^53
/// (any realistic size); for float input the error is that of a double sum (~1e-16 relative).
struct IntegralImage {
  int width = 0;   ///< Image width (px).
  int height = 0;  ///< Image height (px).
  std::vector<double> sums;  ///< (width + 1) * (height + 1) partial sums, see above.

  /// Sum of the pixels in columns [x0, x1] and rows [y0, y1] (inclusive, px), clipped to the image;
  /// 0 when the clipped box is empty.
  double box_sum(int x0, int y0, int x1, int y1) const;
  /// Mean of the pixels of the same clipped box and the number of pixels it holds through `count`;
  /// 0 (and count 0) when the clipped box is empty.
  double box_mean(int x0, int y0, int x1, int y1, int* count = nullptr) const;
};

/// Integral image of a single-channel 8-bit image (intensities 0..255).
/// @throws std::invalid_argument if the image is empty or has more than one channel.
IntegralImage integral_image(const Image<std::uint8_t>& grey);
/// Integral image of a single-channel float image (intensities as given).
/// @throws std::invalid_argument if the image is empty or has more than one channel.
IntegralImage integral_image(const Image<float>& grey);

/// Parameters of the detector, orientation and descriptor. Defaults follow Bay et al. 2008 (see the
/// constants above for the citations); `initial_step` and `hessian_threshold` are this project's
/// choices where the paper leaves the value open.
struct SurfParams {
  /// Keep maxima of det(H_approx) above this ((intensity units)^2; 100 suits 0..255 intensities).
  double hessian_threshold = kSurfHessianThreshold;
  /// Number of octaves, >= 1. Octave o (0-based) has filter sides L = 3 (2^(o+1) (i + 1) + 1) for
  /// layer i: 9, 15, 21, 27 / 15, 27, 39, 51 / 27, 51, 75, 99 / ... (Bay et al. 2008, sec. 3.3).
  int octaves = kSurfOctaves;
  /// Layers (filter sizes) per octave, >= 3; maxima are searched in layers 1 .. layers - 2.
  int layers_per_octave = kSurfLayersPerOctave;
  /// Sampling step (px) of octave 0, >= 1; octave o samples every initial_step * 2^o px.
  int initial_step = kSurfInitialStep;
  /// U-SURF: skip the orientation assignment, every keypoint gets orientation 0 (Bay et al. 2008,
  /// sec. 4.1, "upright" version).
  bool upright = false;
  /// Gaussian sigma of the orientation weights in units of s (Bay: 2; OpenSURF / OpenCV: 2.5).
  double orientation_sigma = kSurfOrientationSigma;
  /// Gaussian sigma of the descriptor weights in units of s (Bay: 3.3).
  double descriptor_sigma = kSurfDescriptorSigma;
  /// Orientation: take the Haar responses at the exact sample points (x + i s, y + j s) by bilinear
  /// interpolation of the responses at the four surrounding pixels, instead of at the nearest pixel.
  /// Not in the paper (a project choice): it costs ~0.5-1 ms per 200 keypoints; in the tests it
  /// raises the share of orientations within 15 degrees after a rotation from 0.77 to 0.80 and the
  /// descriptor nearest-neighbour inlier ratio from 0.87 to 0.91 (worst angles; with the extremum
  /// interpolation bounded to one sample the first share goes from 0.79 to 0.82).
  bool orientation_bilinear = true;
  /// Descriptor: the same bilinear sampling for the 400 descriptor samples. Off by default: four
  /// times the descriptor cost for a gain of about 1 % in matching.
  bool descriptor_bilinear = false;
};

/// One SURF keypoint (interest point).
struct SurfKeypoint {
  double x = 0.0;  ///< Column (px, pixel centres at integers), sub-pixel interpolated.
  double y = 0.0;  ///< Row (px, y down), sub-pixel interpolated.
  /// Box-filter side L (px), interpolated between the layers; the diameter of the keypoint's
  /// neighbourhood in the same sense as cv::KeyPoint::size of OpenCV's SURF (size = 9 s / 1.2).
  double size = 0.0;
  /// Scale s = 1.2 L / 9 (px): the sigma of the Gaussian the box filters approximate (Bay et al.
  /// 2008, sec. 3.3). Note (derived in tests/perception/test_surf.cpp): the area-normalised box
  /// filters respond most strongly to a Gaussian blob of standard deviation sigma_b at L ~ 1.68 * 3
  /// sigma_b, i.e. s ~ 0.67 sigma_b, not at s = sigma_b as Gaussian derivatives would.
  double scale = 0.0;
  /// Dominant orientation (rad, [0, 2 pi), from +x towards +y); 0 for U-SURF.
  double orientation = 0.0;
  /// det(H_approx) at the interpolated extremum ((intensity units)^2), > hessian_threshold.
  double response = 0.0;
  /// Sign of the Laplacian Dxx + Dyy at the detected maximum: -1 for a bright blob on a dark
  /// background, +1 for a dark blob on a bright one (Bay et al. 2008, sec. 4.3).
  int laplacian = 0;
  /// Octave (0-based) the keypoint was found in.
  int octave = 0;
  /// Layer within the octave (1 .. layers_per_octave - 2) of the discrete maximum.
  int layer = 0;
};

/// A 64-D SURF descriptor, unit Euclidean length (all zeros only for a perfectly flat window).
/// Element 4 (4 r + c) + k belongs to subregion row r (along the keypoint's v axis) and column c
/// (along its u axis), k = 0..3: sum du, sum dv, sum |du|, sum |dv|, where u points along the
/// orientation and v 90 degrees from it towards +y.
using SurfDescriptor = std::array<float, kSurfDescriptorLength>;

/// Keypoints with their descriptors, index for index.
struct SurfFeatures {
  std::vector<SurfKeypoint> keypoints;      ///< See SurfKeypoint.
  std::vector<SurfDescriptor> descriptors;  ///< descriptors[i] describes keypoints[i].
};

/// A nearest-neighbour match from a query feature to a train feature.
struct SurfMatch {
  int query = -1;               ///< Index into the query features.
  int train = -1;               ///< Index of the nearest train feature (same Laplacian sign).
  double distance = 0.0;        ///< Euclidean descriptor distance to it (unitless, 0..2).
  double second_distance = 0.0; ///< Distance to the second nearest; +infinity if there is none.
};

/// Options of match_surf.
struct SurfMatchParams {
  /// Accept a match when distance < max_ratio * second_distance (a query with a single candidate
  /// passes). 1.0 keeps every nearest neighbour that is strictly nearer than the second one; use a
  /// value > 1 to keep every nearest neighbour.
  double max_ratio = kSurfMatchRatio;
  /// Compare only features whose Laplacians have the same sign (Bay et al. 2008, sec. 4.3).
  bool same_laplacian_only = true;
};

/// Fast-Hessian detection (Bay et al. 2008, sec. 3; parallel-manipulator paper, sec. 3.1): box-filter
/// Hessian responses per octave and layer, 3 x 3 x 3 non-maximum suppression above the threshold,
/// Newton-step interpolation of (x, y, L) (candidates whose fitted extremum leaves the 3 x 3 x 3
/// samples of the fit, any |offset| > 1 in grid units, are dropped as in OpenCV's SURF, and so are
/// those whose interpolated response H(X^) = H + g.X^ / 2 falls to the threshold or below; the
/// parallel-manipulator paper, sec. 3.1.4, applies its 0.03 contrast test to H(X^) the same way, its
/// text states the inequality both ways), then the orientation of each keypoint unless
/// params.upright. Keypoints come in a fixed order (octave, row, layer, column of the discrete
/// maximum). A response is computed only where the whole filter
/// lies inside the image, so no keypoint lies closer than about half its filter side to the border.
/// Cost: 32 integral-image look-ups per response (20 at unit step) on every grid point of every
/// layer; memory: three grid rows per layer, not whole response maps.
/// @throws std::invalid_argument on invalid params (see SurfParams) or an integral image whose
/// `sums` do not have (width + 1) * (height + 1) entries.
std::vector<SurfKeypoint> detect_surf_keypoints(const IntegralImage& integral, const SurfParams& params = {});

/// Dominant orientation (rad, [0, 2 pi), +x towards +y) of a keypoint at (x, y) with scale s
/// (Bay et al. 2008, sec. 4.1): Haar responses of side 2k + 1 ~ 4s (k = round(2s)) at the 109 points
/// (x + i s, y + j s), i^2 + j^2 <= 36 (bilinear between pixels, or at the nearest pixel, see
/// SurfParams::orientation_bilinear), Gaussian weighted (sigma params.orientation_sigma * s), and an
/// exact sliding window of pi/3 over the sorted response angles (every window that starts at a
/// response angle is tried, so no angular step is involved); the orientation is the direction of the
/// largest summed vector. Returns 0 when every response is zero or the keypoint has a non-finite or
/// non-positive position / scale.
/// @throws std::invalid_argument on invalid params.
double surf_orientation(const IntegralImage& integral, const SurfKeypoint& keypoint, const SurfParams& params = {});

/// The 64-D descriptor of a keypoint at its position, scale and orientation (Bay et al. 2008,
/// sec. 4.2). Samples lie on a 20 x 20 grid of spacing s in the keypoint's rotated frame, centred on
/// it, at ((c - 9.5) s, (r - 9.5) s); each is rounded to the nearest pixel (default; bilinear with
/// SurfParams::descriptor_bilinear), where Haar responses of side 2k + 1 ~ 2s (k = round(s)) are
/// taken along the image axes and rotated into the keypoint frame, then weighted by the Gaussian.
/// Boxes that leave the image are clipped (the Haar response is a difference of means over the
/// parts inside the image). Cost: 400 samples x 2 Haar responses x 8 look-ups. A keypoint with a
/// non-finite or non-positive position / scale gets an all-zero descriptor.
/// @throws std::invalid_argument on invalid params.
SurfDescriptor compute_surf_descriptor(const IntegralImage& integral, const SurfKeypoint& keypoint,
                                       const SurfParams& params = {});

/// compute_surf_descriptor for every keypoint, in order.
/// @throws std::invalid_argument on invalid params.
std::vector<SurfDescriptor> compute_surf_descriptors(const IntegralImage& integral,
                                                     const std::vector<SurfKeypoint>& keypoints,
                                                     const SurfParams& params = {});

/// Integral image, detection (with orientation) and descriptors of an 8-bit grey image.
/// @throws std::invalid_argument on an empty or multi-channel image or invalid params.
SurfFeatures detect_and_describe_surf(const Image<std::uint8_t>& grey, const SurfParams& params = {});
/// Same for a float grey image (choose hessian_threshold for its intensity scale).
/// @throws std::invalid_argument on an empty or multi-channel image or invalid params.
SurfFeatures detect_and_describe_surf(const Image<float>& grey, const SurfParams& params = {});

/// Brute-force nearest-neighbour matching with the distance-ratio test (parallel-manipulator paper,
/// sec. 3.2, eq. 6; Bay et al. 2008, sec. 4.3 for the Laplacian-sign shortcut). For every query
/// feature, the nearest and second-nearest train features (Euclidean distance, only those with the
/// same Laplacian sign unless disabled) are found; the match is kept if it passes the ratio test.
/// Cost O(N_query * N_train * 64). Matches come in query order; ties go to the lower train index.
/// @throws std::invalid_argument if a features object has different numbers of keypoints and
/// descriptors.
std::vector<SurfMatch> match_surf(const SurfFeatures& query, const SurfFeatures& train,
                                  const SurfMatchParams& params = {});

}  // namespace twinrig::perception
