#pragma once
// Object contour tracking of Hui et al., sec. III-A to III-C, frame after frame: the user's fixation
// point selects the object in the first frame's depth (object_selection.hpp); its window and the
// fixation point define a log-polar map (log_polar.hpp); U or V, whichever varies more over the
// window in the first frame, is segmented by the fast two-list level set (fast_level_set.hpp) in the
// log-polar domain; every later frame starts from the previous frame's curve. The contour comes back
// in image pixels.
//
// Frames and units as in object_selection.hpp: pixels of the colour image (registered depth), x right,
// y down. No OpenCV or PCL in this header.
#include <Eigen/Core>

#include <optional>

#include "twinrig/perception/camera_intrinsics.hpp"
#include "twinrig/perception/contour_dtw.hpp"
#include "twinrig/perception/fast_level_set.hpp"
#include "twinrig/perception/image.hpp"
#include "twinrig/perception/log_polar.hpp"
#include "twinrig/perception/object_selection.hpp"

namespace twinrig::perception {

/// How far (px) ContourTracker::occluding_edges looks inwards from a contour point for the object's
/// depth (ours, not in the paper). A structured-light sensor has no reading where its projector's
/// light is blocked: beside an occluder (a finger 2-7 cm above the object, seen by a Kinect 0.46 m
/// above it, whose projector is 7.5 cm beside the camera) the object is in a shadow
/// fx b (1 / z_occluder - 1 / z_object) = 5-15 px wide, more along an oblique ray. Searching only
/// 6 px left the finger edges on the shadow side unmarked.
inline constexpr int kOcclusionInwardSearchPx = 24;

/// Contour points nearer the fixation point than this (px) are rays the tracker lost, not outline
/// (ours, not in the paper): the user clicks inside the object, whose outline is tens of pixels away,
/// but when a fingertip comes to lie over the click, the log-polar rays through it are blocked at the
/// centre, and the level set, which only moves its boundary, cannot grow back past the fingertip
/// along them; those rows keep a crossing at the first rings (within ~5 px of the click).
inline constexpr double kBlockedRayRadiusPx = 8.0;

/// Spacing (px) the contour is divided to for the comparison (ours): the paper compares the pixel
/// chains of binary images, whose "continuous pixels" are 1 px apart; the tracker has one point per
/// log-polar angle, 2-6 px apart along the outline, so a run of 4 of them is 8-24 px of outline.
inline constexpr double kOutlineSpacingPx = 1.0;

/// Steps between consecutive points of a tracker's contour longer than this (px) are jumps, not outline
/// (ContourTracker::outline): along the object's own outline, one log-polar angle (2.16 deg) apart at
/// 60-95 px from the click, the steps are 3-7 px; a ray that ends on a finger's edge next to one that
/// ends on the outline beyond the finger makes a step of 20-60 px.
inline constexpr double kMaxOutlineStepPx = 10.0;

/// How ContourTracker::outline prepares the contour for the comparison (ours; each can be turned off).
struct OutlineParams {
  /// Occluding edges: the outside nearer the camera by more than this (m); 0 marks none.
  double occlusion_margin_m = 0.005;
  /// How far inwards the occlusion test looks for the object's depth (px).
  int occlusion_inward_search_px = kOcclusionInwardSearchPx;
  /// Points this near the fixation point (px) are blocked rays; 0 marks none.
  double blocked_ray_radius_px = kBlockedRayRadiusPx;
  /// Divide the contour into steps of at most this (px); 0 keeps one point per angle.
  double spacing_px = kOutlineSpacingPx;
  /// Longer steps between the tracker's points are jumps: the points divided along them are left out.
  double max_step_px = kMaxOutlineStepPx;
};

struct ContourTrackerParams {
  ObjectSelectionParams selection;
  /// Level-set parameters; wrap_rows is always set (theta is periodic).
  FastLevelSetParams level_set;
  /// Log-polar resolution (Hui et al., sec. III-C: 93 x 167).
  int rings = kHuiLogPolarRings;
  int angles = kHuiLogPolarAngles;
  /// Place each contour point where the chroma, sampled in the image between the inside and the
  /// outside log-polar pixel, crosses halfway between the region means, instead of halfway between the
  /// two pixels. Not in the paper: 93 rings over a ~95 px radius are ~3 px apart at 60 px from the
  /// fixation point, so contours quantised to the rings differ by 3 px where nothing moved.
  bool subpixel_contour = true;
  /// Keep only the outer contour: per theta row of the log-polar image, the edge beyond the region's
  /// outermost pixel (one point per angle, in angle order). Not stated in the paper, whose contour is
  /// the object's outline: without it, holes and inlets of the region (shadows of the fingers on the
  /// object, the pixels right at the fixation point) add points inside the object.
  bool outer_contour_only = true;
};

/// What ContourTracker::start found.
struct ContourTrackStart {
  ObjectSelection selection;     ///< object selection in the first frame's depth
  PixelRect window;              ///< the selection window (the log-polar map covers it)
  ChromaChannel channel = ChromaChannel::kU;
  double std_u = 0, std_v = 0;   ///< over the window, first frame
  LevelSetRunStats level_set;    ///< the first segmentation
};

class ContourTracker {
 public:
  /// @throws std::invalid_argument on out-of-range parameters.
  explicit ContourTracker(const ContourTrackerParams& params = {});

  /// First frame: selects the object under `fixation_px` in `depth_m` (metres, registered to `rgb`,
  /// intrinsics `k`), chooses U or V over the window, initialises the level set from the object
  /// cluster's bounding box and segments. When the selection fails (see ObjectSelection::status) the
  /// tracker stays unstarted and the result says why.
  /// @throws std::invalid_argument on images of mismatched size or channels.
  const ContourTrackStart& start(const ColourImage& rgb, const DepthImage& depth_m, const CameraIntrinsics& k,
                                 const Eigen::Vector2d& fixation_px);

  /// Next frame (same size as the first): the level set evolves from the previous frame's curve.
  /// @throws std::logic_error before a successful start().
  LevelSetRunStats track(const ColourImage& rgb);

  bool started() const { return started_; }
  /// The result of the last start().
  const ContourTrackStart& start_result() const { return start_; }
  /// The current contour in image pixels: the level set's zero crossings mapped back from log-polar
  /// (refined to sub-pixel edges with subpixel_contour). Empty before start.
  Contour contour() const;
  /// Per point of contour(): 1 where the contour is an occluding edge, i.e. the depth just outside it
  /// (nearest reading within 12 px) is nearer the camera than the depth just inside by more than
  /// `margin_m` (a finger lying over the object), or there is no reading at all within 12 px outside
  /// (an occluder nearer than the sensor's minimum range); 0 where it is the object's own outline or
  /// the object has no reading there. The depth inside is the first reading within
  /// `inward_search_px` px inwards along the ray from the fixation point (the object beside an
  /// occluder lies in its projector shadow; see kOcclusionInwardSearchPx). `depth_m`: the frame's
  /// metric depth, registered to the colour image.
  /// @throws std::invalid_argument on a depth image of another size or a negative search.
  std::vector<std::uint8_t> occluding_edges(const DepthImage& depth_m, double margin_m,
                                            int inward_search_px = kOcclusionInwardSearchPx) const;
  /// Per point of contour(): 1 where it lies within `radius_px` of the fixation point, a ray blocked
  /// at the centre (see kBlockedRayRadiusPx), else 0. Empty before start.
  std::vector<std::uint8_t> blocked_rays(double radius_px = kBlockedRayRadiusPx) const;
  /// The current contour as the material comparison takes it: in traversal order (by angle about the
  /// fixation point), divided into steps of at most `p.spacing_px` (densify_closed_contour), each point
  /// flagged where it is left out of DIST_l: an occluding edge, a blocked ray, or a point divided along
  /// a jump longer than `p.max_step_px`. Marked, not removed, they keep both sides of a gap apart in the
  /// alignment. Empty before start.
  /// @throws std::invalid_argument as occluding_edges, or on a negative spacing or radius.
  FlaggedContour outline(const DepthImage& depth_m, const OutlineParams& p = {}) const;
  const LogPolarMap& map() const { return *map_; }
  const FastLevelSet& level_set() const { return level_set_; }

 private:
  struct Crossing {
    Eigen::Vector2d mid, inside, outside;  // image pixels: the zero crossing and its two log-polar pixels
  };
  std::vector<Crossing> crossings() const;

  ContourTrackerParams params_;
  ContourTrackStart start_;
  std::optional<LogPolarMap> map_;  // in window coordinates
  Image<float> chroma_;             // the chosen component over the window, latest frame
  FastLevelSet level_set_;
  bool started_ = false;
  int width_ = 0, height_ = 0;
};

}  // namespace twinrig::perception
