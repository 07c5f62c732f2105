#pragma once
// Finger counting of the parallel-manipulator paper (sec. 4): RGB -> HSI (eq. 8), the skin test
// (eq. 9), the area filter against skin-like noise (eq. 10), the palm centre from the distance
// transform, erosion and dilation of the hand by a structuring element sized from the hand width
// (eq. 11, 12), the finger region F_R = I - R_p2 (eq. 13) and the count of its components.
// Interpretation of the printed thresholds and the finger rule: docs/gesture.md.
// Images are in the camera's own layout (u right, v down, row 0 at the top); all sizes in pixels.
#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "twinrig/perception/image.hpp"

namespace twinrig::perception {

/// One pixel in the HSI space of eq. 8.
struct Hsi {
  double h_deg = 0.0;  ///< hue, degrees in [0, 360); 0 (red) for achromatic pixels (R = G = B)
  double s = 0.0;      ///< saturation 1 - 3 min(R, G, B) / (R + G + B), in [0, 1]; 0 for black
  double i = 0.0;      ///< intensity (R + G + B) / 3, in [0, 1]
};

/// Eq. 8 on one pixel with R, G, B in [0, 1]: H = acos(((R-G) + (R-B)) / 2 / sqrt((R-G)^2 + (R-B)(G-B))),
/// H = 360 deg - H when B > G.
Hsi rgb_to_hsi(double r, double g, double b);

/// The hue of eq. 9 as a fraction of a turn measured from cyan (180 deg): ((H + 180 deg) mod 360) / 360.
/// On this scale red is 0.5, and the printed 0.4 < H < 0.6 is every hue within 36 deg of red (324..36 deg),
/// the usual skin range (docs/gesture.md).
double skin_hue_fraction(double h_deg);

/// Thresholds of the skin test and the finger count; defaults are the paper's where it gives them.
struct GestureParams {
  // Skin test (eq. 9) on the hue fraction of skin_hue_fraction() and on S of eq. 8.
  double hue_min = 0.4;               ///< paper eq. 9: 0.4 < H
  double hue_max = 0.6;               ///< paper eq. 9: H < 0.6
  double hue_offset_deg = 180.0;      ///< the hue scale's zero, degrees (180: measured from cyan, see above)
  double saturation_min = 0.1;        ///< paper eq. 9: 0.1 < S
  double saturation_max = 0.9;        ///< paper eq. 9: S < 0.9; 1 means no upper bound (S <= 1)
  /// Not in the paper: pixels darker than this intensity (0..1) are not held to saturation_max. A real
  /// webcam clips the blue and green of shadowed skin to black first, so dim skin reaches S = 1
  /// (docs/gesture.md); bright saturated colours (a red ball) stay out. 0 = off.
  double dark_intensity = 0.12;
  /// Not in the paper: pixels darker than this intensity (0..1) have no reliable hue and are not skin.
  double intensity_min = 0.01;
  /// Not in the paper: count_fingers() first reduces the image by an integer factor (area averaging)
  /// until its shorter side is at most this many pixels (0 = never). Every size in the count is a
  /// fraction of the image or of the hand, so the count does not depend on the resolution, and a 640x480
  /// frame costs a quarter; the result is reported in the input image's pixels.
  int working_size = 240;
  /// Not in the paper: the image is smoothed by a Gaussian of this standard deviation, as a fraction of
  /// the image's shorter side (0 = off; 0.003125 is 1.5 px of a 640x480 webcam), before the skin test, so
  /// that sensor noise and JPEG blocks do not scatter the hue of dim skin.
  double smoothing_sigma = 0.003125;
  /// Not in the paper: the skin test adapts to the image. Eq. 9 gives a seed; the largest seed component's
  /// colours (log-chromaticity and log-intensity) and the image border's colours (the wall, or a background
  /// frame's pixels where one is given) are each fitted by a Gaussian, and a pixel is skin when it is closer
  /// to the skin's than to the background's (quadratic discriminant) and within `skin_gate` (squared
  /// Mahalanobis distance) of the skin's. Light, unsaturated skin before a bright wall and dim skin in a
  /// dark room are both found from their own statistics (docs/gesture.md).
  bool adapt_skin = true;
  double skin_gate = 16.0;             ///< squared Mahalanobis distance to the skin's Gaussian (3 dof)
  int adapt_iterations = 2;            ///< refits of the skin's Gaussian on the refined hand
  /// Width of the image border ring whose pixels model the background, as a fraction of the shorter side.
  double border_ring = 0.03;

  // Area filter (eq. 10): skin components smaller than this fraction of the image are noise; the hand is
  // the largest of the rest (0.0049: 1500 px of a 640x480 frame).
  double min_hand_area = 0.0049;
  /// Holes inside the hand component (specular spots, shadows) are filled before the distance transform.
  bool fill_holes = true;

  // Morphology (sec. 4.4). Hand width W = 2 r, r the distance-transform maximum; finger width W / 4.
  /// Diameter of the disc S as a multiple of the finger width W / 4: S must erase every finger (paper:
  /// "erode the fingers completely"), so > 1; 2 keeps fingers up to twice the nominal width out of R_p1.
  double structuring_factor = 2.0;
  /// Diameter of the dilating disc over that of the eroding one: 1 is the paper's "same structuring
  /// element" (chosen on both real hand sets together, docs/gesture.md); more makes R_p2 cover the
  /// palm's rounded corners.
  double dilation_factor = 1.0;

  // The finger rule on the components of F_R (docs/gesture.md).
  /// A finger's area must be at least this many (W / 4)^2: an extended finger sticks out of R_p2 by more
  /// than its width. Measured on the gesture_counting renders: extended fingers >= 2.1, the knuckles of
  /// curled fingers <= 0.61 (docs/gesture.md).
  double finger_min_area = 1.2;
  /// Its farthest pixel must lie at least this many r from the palm centre (0 = off). On the twin's hand
  /// extended fingers reach >= 2.7 r and curled ones <= 1.95 r, but a real little finger reaches only
  /// 2.0-2.3 r, so the default tests the protrusion below instead.
  double finger_min_reach = 0.0;
  /// It must stick out of the palm region R_p2 by at least this many finger widths W / 4 (its farthest
  /// pixel's distance from R_p2; 0 = off): independent of the finger's length relative to the palm.
  double finger_min_protrusion = 1.2;
  /// Fingers held together merge into one component of F_R above the palm. A component counts as many
  /// fingers as it has tips: the most pieces it falls into when cut at growing distances from R_p2 (steps
  /// of a quarter finger width), each piece reaching at least `split_min_tip` finger widths beyond the cut
  /// and covering at least split_min_tip / 2 (W / 4)^2. 0 = off (a component is one finger).
  double split_min_tip = 0.6;
  /// Components touching the image border are not counted at all (the forearm leaves the frame). Off:
  /// a finger cut by the border counts unless it lies on the wrist side (a hand filling the frame).
  bool ignore_border_components = false;
  /// Wrist side: where the hand leaves the image (the mean of its pixels on the image border) is the
  /// forearm's direction from the palm centre; components whose centroid lies within this angle (deg) of
  /// it are pieces of the wrist or forearm, not fingers (the thumb sits at 90 deg or more). 0: off; the
  /// rule is also off when the hand does not touch the border.
  double wrist_side_deg = 60.0;
  /// Keep the intermediate masks in GestureResult (costs copies).
  bool keep_debug = false;
};

/// One component of F_R with the quantities the finger rule looks at.
struct FingerCandidate {
  int area_px = 0;
  double reach_px = 0.0;           ///< farthest pixel's distance from the palm centre
  double protrusion_px = 0.0;      ///< farthest pixel's distance from the palm region R_p2
  Eigen::Vector2d centroid_px{0, 0};
  bool touches_border = false;
  bool wrist_side = false;         ///< centroid within wrist_side_deg of the forearm's direction
  bool counted = false;            ///< passed the finger rule
  int tips = 1;                    ///< fingers it holds (split_min_tip); counted components add this many
};

/// The outcome of counting the fingers of one image.
struct GestureResult {
  bool hand_found = false;                    ///< a skin component survived the area filter
  int fingers = 0;                            ///< extended fingers, 0..5 (more if the mask holds more)
  Eigen::Vector2d palm_centre_px{0, 0};       ///< distance-transform maximum (u, v), pixels
  double palm_radius_px = 0.0;                ///< its value: distance to the nearest non-hand pixel
  bool forearm_found = false;                 ///< the hand touches the image border
  Eigen::Vector2d forearm_direction{0, 1};    ///< unit vector from the palm centre to where the hand leaves the image
  double hand_width_px = 0.0;                 ///< 2 x palm_radius_px (paper Fig. 9)
  double structuring_diameter_px = 0.0;       ///< of the eroding disc S
  int hand_area_px = 0;                       ///< area of the hand component (eq. 10), after hole filling
  bool skin_adapted = false;                  ///< the skin test was refined from the image (adapt_skin)
  int skin_components = 0;                    ///< components of the skin mask
  int rejected_components = 0;                ///< of them, removed by the area filter (or not the largest)
  std::vector<FingerCandidate> candidates;    ///< components of F_R
  // Debug masks (0 / 255), filled when GestureParams::keep_debug.
  Image<std::uint8_t> skin_mask;              ///< eq. 9 on every pixel
  Image<std::uint8_t> hand_mask;              ///< I: the hand after the area filter
  Image<std::uint8_t> palm_mask;              ///< R_p2
  Image<std::uint8_t> finger_mask;            ///< F_R
};

/// Eq. 9 alone (after the smoothing) on every pixel of an 8-bit RGB image: 255 skin, 0 not. The paper's
/// test, the seed of skin_mask(). @throws std::invalid_argument if the image is not 3-channel.
Image<std::uint8_t> hsi_skin_mask(const ColourImage& rgb, const GestureParams& p = {});

/// The skin and what is not background in one image (segment_skin()).
struct SkinSegmentation {
  Image<std::uint8_t> skin;        ///< 255 skin, 0 not
  /// 255 where the pixel is unlike the background (the hand, a sleeve, an arm), 0 where it is like it;
  /// empty when the skin test did not adapt. Where it meets the image border the arm enters the frame.
  Image<std::uint8_t> foreground;
  bool adapted = false;            ///< the skin test was refined from the image (adapt_skin)
};

/// The skin mask the count uses: hsi_skin_mask(), refined from the image's own statistics when
/// `adapt_skin` (see GestureParams). `background`, when given, is the same camera's frame of the empty
/// scene (same size): its pixels model the background instead of the image border.
/// @throws std::invalid_argument for a non-RGB image or a background of another size.
SkinSegmentation segment_skin(const ColourImage& rgb, const GestureParams& p = {}, const ColourImage* background = nullptr);

/// segment_skin(...).skin.
Image<std::uint8_t> skin_mask(const ColourImage& rgb, const GestureParams& p = {}, const ColourImage* background = nullptr);

/// Counts the fingers of a binary mask (non-zero = skin): area filter, distance transform, opening
/// with the sized disc, F_R, the finger rule. `foreground`, when given (same size, non-zero = not
/// background), tells where the arm leaves the image even when a sleeve covers it: the forearm's
/// direction is taken from the border pixels of the foreground region that holds the hand.
/// @throws std::invalid_argument for a multi-channel image or a foreground of another size.
GestureResult count_fingers_in_mask(const Image<std::uint8_t>& mask, const GestureParams& p = {},
                                    const Image<std::uint8_t>* foreground = nullptr);

/// segment_skin() followed by count_fingers_in_mask(). @throws std::invalid_argument for a non-RGB image.
GestureResult count_fingers(const ColourImage& rgb, const GestureParams& p = {}, const ColourImage* background = nullptr);

/// Checks the parameters. @throws std::invalid_argument naming the field that is out of range.
void validate(const GestureParams& p);

}  // namespace twinrig::perception
