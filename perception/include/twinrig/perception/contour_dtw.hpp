#pragma once
// Contour sequences, banded dynamic time warping (DTW) and the material classifier of Hui et al.,
// sec. III-D ("Object Material Characterization"). Everything here works in image pixels:
// x to the right, y down, origin at the top-left pixel, as the camera's own image layout.
// Only Eigen and the standard library are used, so this header is light to include.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

namespace twinrig::perception {

/// A 2-D contour: boundary pixels in image coordinates (px; x right, y down). Order is not implied.
using Contour = std::vector<Eigen::Vector2d>;

/// A DTW warping path: (i, j) index pairs from (0, 0) to (M - 1, N - 1), each step one of
/// (+1, 0), (0, +1), (+1, +1).
using WarpPath = std::vector<std::pair<int, int>>;

/// Hui et al., sec. III-D: DTW band v = max(max(M, N) / 5, |M - N|); this is the divisor 5.
inline constexpr int kBandDivisor = 5;
/// Hui et al., sec. III-D: a DIST_l larger than 4 px counts as a displacement, smaller as noise.
inline constexpr double kDisplacementThresholdPx = 4.0;
/// Hui et al., sec. III-D: a contour is deformed when more than 3 continuous entries are displaced.
inline constexpr int kMaxUndeformedRun = 3;
/// Hui et al., sec. III-D: threshold thr = 0.75 on the score of eq. 7 (set empirically).
inline constexpr double kScoreThreshold = 0.75;
/// Largest step (px) between consecutive input pixels for the input to count as an ordered closed
/// chain (8-connected neighbours are at most sqrt(2) px apart).
inline constexpr double kMaxChainStepPx = 1.5;

/// `max_chain_step_px` for input known to be in traversal order (a tracker's contour, one point per
/// angle about a point inside it): its order is kept whatever the steps between points.
inline constexpr double kOrderedTraversal = std::numeric_limits<double>::infinity();

/// How `order_contour` put the pixels in sequence.
enum class ContourOrderMethod {
  kChain,      ///< The input was a closed chain of neighbouring pixels; its traversal was kept
               ///< (reversed if needed) and rotated to the start pixel. Works for any simple contour.
  kAngleSort,  ///< The pixels were sorted by their screen angle about the centre. Exact only for
               ///< contours that are star-shaped about their centre (each ray meets them once).
};

/// The contour sequence of Hui et al., sec. III-D: centre, principal axes and ordered pixels.
///
/// Ordering convention (all in image pixels, y down): the screen angle of a pixel p about the
/// centre c is theta(p) = atan2(-(p.y - c.y), p.x - c.x), i.e. the usual mathematical angle of the
/// picture as a person sees it on screen (0 along +x, pi/2 straight up the screen = towards smaller
/// y). `points[0]` is the pixel with x > c.x closest in angle to theta = 0 (the paper's "slope 0,
/// right of the centre"; ties go to the farther pixel, then to the earlier input pixel). The
/// following pixels go counter-clockwise as seen on screen (theta increasing): right, then up the
/// screen, left, down. In the image's own y-down frame that traversal has a negative shoelace area
/// (it is clockwise there), and the second pixel of a circle has a smaller y than the first.
struct ContourSequence {
  /// Centre cntr (px): the mean of the pixels, the origin of the principal component analysis.
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  /// Principal axes as unit columns (major axis first), in image coordinates.
  Eigen::Matrix2d axes = Eigen::Matrix2d::Identity();
  /// Variances of the pixels along `axes` (px^2), descending.
  Eigen::Vector2d axis_variances = Eigen::Vector2d::Zero();
  /// The pixels in sequence (px), as described above.
  Contour points;
  /// Which ordering was used.
  ContourOrderMethod method = ContourOrderMethod::kAngleSort;
  /// Input index of every point of `points` (points[k] is input pixel source[k]).
  std::vector<std::size_t> source;
  /// Per point of `points`: non-zero where the contour is an occluding edge (something in front of the
  /// object ends it there, e.g. a finger), not the object's own outline. Empty: no point is.
  std::vector<std::uint8_t> occluded;
};



/// Builds the contour sequence of Hui et al., sec. III-D from boundary pixels (px).
///
/// If consecutive input pixels, including last-to-first, are at most `max_chain_step_px` apart the
/// input is taken as an ordered closed chain: its order is kept, reversed when it runs clockwise on
/// screen, and rotated to start at the start pixel (method kChain; correct for non-star-shaped
/// contours too). Otherwise the pixels are sorted by screen angle about the centre, ties by
/// decreasing distance from the centre, then by input index (method kAngleSort); this is correct
/// only for contours that are star-shaped about their centre. Duplicate pixels are kept.
/// @throws std::invalid_argument if `pixels` is empty.
ContourSequence order_contour(const Contour& pixels, double max_chain_step_px = kMaxChainStepPx);

/// Same, with a flag per input pixel marking occluding edges (something in front of the object ends
/// the contour there): the flags go into ContourSequence::occluded, and the centre and axes are those
/// of the unmarked pixels, the object's own outline (of all pixels if every one is marked). Not in the
/// paper; see MaterialClassifierParams::skip_occluded.
/// @throws std::invalid_argument if `pixels` is empty or the flags differ from it in number.
ContourSequence order_contour(const Contour& pixels, const std::vector<std::uint8_t>& occluded,
                              double max_chain_step_px = kMaxChainStepPx);

/// An ordered closed contour and, per point, whether it is left out of DIST_l (an occluding edge, a
/// blocked ray, an unseen stretch; see ContourSequence::occluded). `left_out` empty: no point is.
struct FlaggedContour {
  Contour points;
  std::vector<std::uint8_t> left_out;
};

/// The contour of Hui et al. is the boundary of a binary image (bw0, bw1, bw2): a chain of
/// neighbouring pixels, and the deformation test counts "continuous pixels" of it. This divides every
/// segment of an ordered closed contour (the last point back to the first included) evenly into steps
/// of at most `spacing_px`, so that consecutive points are that far apart, as pixels of such a chain
/// are. The original points keep their flag; a new point is left out where either end of its segment
/// is (a segment to a point off the outline is no observed outline either), or where the segment is
/// longer than `max_step_px` (the outline between two points that far apart was not seen).
/// @throws std::invalid_argument if `spacing_px` or `max_step_px` is not positive, or `left_out` is
/// neither empty nor as long as `points`.
FlaggedContour densify_closed_contour(const FlaggedContour& contour, double spacing_px,
                                      double max_step_px = std::numeric_limits<double>::infinity());

/// Local cost and total of the scalar DTW.
enum class DtwCost {
  kAbsolute,         ///< local cost |a - b|; distance = sum along the path.
  kSquaredThenRoot,  ///< local cost (a - b)^2; distance = sqrt of the sum (as the Python package
                     ///< dtaidistance computes it).
};

/// Result of a DTW between sequences of lengths M and N.
struct DtwResult {
  /// DTW distance (units of the inputs); +inf when the band admits no path.
  double distance = 0.0;
  /// Accumulated cost, M x N. Only cells inside the band hold values; cells outside are +inf.
  /// With kSquaredThenRoot it holds accumulated squared costs (before the final square root).
  Eigen::MatrixXd accumulated;
  /// The optimal warping path from (0, 0) to (M - 1, N - 1); empty when there is no path.
  /// Ties between predecessors go to (i-1, j-1), then (i-1, j), then (i, j-1).
  WarpPath path;
};

/// Sakoe-Chiba band radius of Hui et al., sec. III-D: v = max(max(M, N) / 5, |M - N|), with
/// integer division. Because v >= |M - N| the band always admits a path.
int default_band(int m, int n);

/// Banded DTW over scalar sequences with steps (i-1, j), (i, j-1), (i-1, j-1).
/// Cell (i, j) is inside the band when |i - j| <= band (Sakoe-Chiba radius); a negative `band`
/// means no constraint. A band smaller than |M - N| admits no path: distance +inf, empty path.
/// @throws std::invalid_argument if `a` or `b` is empty.
DtwResult dtw(const std::vector<double>& a, const std::vector<double>& b, int band, DtwCost cost);

/// DTW of two contour sequences with the Euclidean distance between pixels as local cost (px) and
/// the sum along the path as distance (Hui et al., sec. III-D). `band` is the Sakoe-Chiba radius in
/// samples as for `dtw` (negative = none); nullopt takes `default_band(M, N)`.
/// If `about_centres` is true the local cost is ||(p_m - cntr1) - (q_n - cntr2)|| instead of
/// ||p_m - q_n|| (not in the paper; it makes the alignment ignore a shift of the whole contour).
/// @throws std::invalid_argument if either sequence has no points.
DtwResult dtw_contours(const ContourSequence& c1, const ContourSequence& c2,
                       std::optional<int> band = std::nullopt, bool about_centres = false);

/// The parameters of the contour comparison and of the material classifier, with the defaults of
/// Hui et al., sec. III-D.
struct MaterialClassifierParams {
  /// Band radius (samples) before the paper's v = max(v, |M - N|); nullopt = max(M, N) / band_divisor.
  std::optional<int> band;
  /// Hui et al., sec. III-D: v = max(M, N) / 5.
  int band_divisor = kBandDivisor;
  /// Hui et al., sec. III-D: DIST_l above 4 px is a displacement (px).
  double displacement_threshold_px = kDisplacementThresholdPx;
  /// Hui et al., sec. III-D: deformed when more than 3 continuous path entries are displaced.
  int max_undeformed_run = kMaxUndeformedRun;
  /// Hui et al., sec. III-D: thr = 0.75 on the score of eq. 7.
  double score_threshold = kScoreThreshold;
  /// Count a displaced run across the end and the start of the path as one run (the contour is
  /// closed, so its last and first pixels are neighbours). Not stated in the paper.
  bool runs_wrap_around = true;
  /// Align about the centres (see `dtw_contours`). The paper aligns image pixels: false.
  bool align_about_centres = false;
  /// Leave out of DIST_l (and so of the score) every path entry that pairs a point marked occluded in
  /// either sequence (ContourSequence::occluded); for the deformation test such entries break a run. Not in the paper: seen from
  /// above, the Barrett fingers lie over the object, and their edges, which move as the fingers close,
  /// are no part of the object's shape. The points still count for the centre and the alignment.
  bool skip_occluded = true;
  /// With skip_occluded, also skip this many contour samples on either side of an occluded one (ours;
  /// 2 measured worse over the 80-run experiment than 0: it hides the sponge's partial recovery).
  int occlusion_dilation = 0;
  /// Measure the second contour's distances from the first contour's centre moved by the median
  /// displacement of the paired points (the unoccluded ones), instead of from its own PCA centre.
  /// The paper's score "takes into account shifting" of the object in the hand; with fingers covering
  /// different parts of the outline in the two frames, the PCA centres of the visible points shift by
  /// more or less than the object does. Not in the paper's text.
  bool shift_from_path = true;
};

/// DIST_l = | ||p_m - cntr1|| - ||q_n - cntr2|| | for every pair (m, n) of `path` (px),
/// Hui et al., sec. III-D.
/// @throws std::out_of_range if the path indexes outside the sequences.
std::vector<double> centre_distance_differences(const ContourSequence& c1, const ContourSequence& c2,
                                                const WarpPath& path);

/// Score of Hui et al., eq. 7: exp(-(1/L) sum_l DIST_l) over the L entries of `dist` (px);
/// 1 for identical contours, towards 0 as they differ. 1 for an empty sequence.
double warping_score(const std::vector<double>& dist);

/// Length of the longest run of consecutive entries of `dist` larger than `threshold_px`; with
/// `wrap_around` a run may continue from the last entry to the first (capped at the length).
int longest_displaced_run(const std::vector<double>& dist, double threshold_px, bool wrap_around);

/// Hui et al., sec. III-D: deformed when more than `max_undeformed_run` consecutive entries of
/// `dist` exceed `threshold_px` (defaults: more than 3 entries above 4 px).
bool is_deformed(const std::vector<double>& dist, double threshold_px = kDisplacementThresholdPx,
                 int max_undeformed_run = kMaxUndeformedRun, bool wrap_around = true);

/// Everything the comparison of two contours finds.
struct ContourComparison {
  bool deformed = false;      ///< the deformation test of sec. III-D.
  double score = 1.0;         ///< eq. 7 (computed even when not deformed).
  std::vector<double> dist;   ///< DIST_l along the path (px), without the skipped entries.
  WarpPath path;              ///< the warping path.
  int longest_run = 0;        ///< longest run of displaced entries (path entries).
  int band = 0;               ///< band radius used (samples).
  int skipped = 0;            ///< path entries left out of `dist` (occluded points, see skip_occluded).
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();  ///< second centre - first centre used for DIST_l (px)
  double dtw_distance = 0.0;  ///< DTW distance: sum of local costs along the path (px); with
                              ///< shift_from_path, of the second contour moved back by `shift`.
};

/// Compares two contour sequences as in Hui et al., sec. III-D: banded DTW with band
/// v = max(params.band or max(M, N) / params.band_divisor, |M - N|), DIST_l along the path, the
/// deformation test and the score of eq. 7.
/// @throws std::invalid_argument if either sequence has no points.
ContourComparison compare_contours(const ContourSequence& c1, const ContourSequence& c2,
                                   const MaterialClassifierParams& params = {});

/// Whether a comparison counts as "the same contour": not deformed, or score >= score_threshold.
bool contours_match(const ContourComparison& comparison, const MaterialClassifierParams& params = {});

/// `contours_match(compare_contours(c1, c2, params), params)`.
bool contours_match(const ContourSequence& c1, const ContourSequence& c2,
                    const MaterialClassifierParams& params = {});

/// Material classes of Hui et al., Table I.
enum class Material { kRigid, kElastic, kPlastic, kElastoPlastic };

/// "rigid", "elastic", "plastic" or "elasto-plastic".
std::string_view to_string(Material material);

/// The decision of one squeeze-release trial and the three comparisons behind it.
struct MaterialDecision {
  Material material = Material::kRigid;
  ContourComparison initial_vs_deformed;   ///< bw0 vs bw1
  ContourComparison initial_vs_released;   ///< bw0 vs bw2
  ContourComparison deformed_vs_released;  ///< bw1 vs bw2
};

/// Classifies one trial from bw0 (initial contour), bw1 (most deformed) and bw2 (released).
/// Fig. 6 of Hui et al. is missing from the text; the rule implemented (FACTS.md reading of
/// sec. III-D and Table I), with "matches" as in `contours_match`:
///   bw1 matches bw0 -> rigid; else bw2 matches bw0 -> elastic; else bw2 matches bw1 -> plastic;
///   else elasto-plastic.
/// All three comparisons are computed and returned whatever the outcome.
/// @throws std::invalid_argument if a sequence has no points.
MaterialDecision classify_material(const ContourSequence& bw0, const ContourSequence& bw1,
                                   const ContourSequence& bw2, const MaterialClassifierParams& params = {});

/// One squeeze-release trial: the three contour sequences of `classify_material`.
struct SqueezeTrial {
  ContourSequence initial;        ///< bw0
  ContourSequence most_deformed;  ///< bw1
  ContourSequence released;       ///< bw2
};

/// Vote over trials (Hui et al., sec. IV: three trials, voted): the class with the most votes;
/// a tie goes to the tied class that occurs first in `trials` (so the result depends only on the
/// sequence of votes).
/// @throws std::invalid_argument if `trials` is empty.
Material vote_material(const std::vector<Material>& trials);

/// Classifies every trial and votes as `vote_material` does.
/// @throws std::invalid_argument if `trials` is empty or a sequence has no points.
Material classify_trials(const std::vector<SqueezeTrial>& trials, const MaterialClassifierParams& params = {});

}  // namespace twinrig::perception
