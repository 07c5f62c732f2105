#pragma once
// Enrolling the user's own deck: the card in a photo found and rectified to a face image that the card
// database reads (`twinrig cards enrol`). One card per photo, on any background darker or more textured
// than the card stock; any turn and a moderate perspective. Method and figures: docs/cards.md, "Your own deck".
#include <array>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "twinrig/perception/image.hpp"

namespace twinrig::perception {

/// A card's outline in a photo: its corners (px, image coordinates) in face order TL, TR, BR, BL of an
/// upright (portrait) face; which short side is the top is a guess (court cards are point-symmetric).
struct CardOutline {
  std::array<Eigen::Vector2d, 4> corners;
  double area_fraction = 0;  ///< of the photo
};

/// How a card is told from its background.
struct CardFinderParams {
  int working_width_px = 640;        ///< photos are searched at this width (aspect kept)
  double min_area_fraction = 0.02;   ///< smaller bright quadrilaterals are not the card
  double max_area_fraction = 0.95;
  double aspect = 88.0 / 63.0;       ///< the face's height / width (a poker card, 63 x 88 mm)
  double aspect_tolerance = 0.35;    ///< relative: the outline's side ratio may stray this far (perspective)
  /// Least (inside saturation - border saturation) x border brightness of the rectified quadrilateral: a
  /// court card's print is saturated inks within pale, bright stock
  double min_likeness = 0.08;
};

/// The card in `photo`, or nothing with `why` set (no bright quadrilateral, too small, not card-shaped).
std::optional<CardOutline> find_card(const ColourImage& photo, const CardFinderParams& params, std::string* why = nullptr);

/// The card's face, rectified from `photo` by the homography of `outline` onto a width x height image.
ColourImage rectify_card(const ColourImage& photo, const CardOutline& outline, int width, int height);

/// A `width` px wide thumbnail of `photo` showing what the finder saw: the outline in green with its top
/// side thicker, or the whole thumbnail crossed out in red when there is none.
ColourImage card_thumbnail(const ColourImage& photo, const std::optional<CardOutline>& outline, int width);

}  // namespace twinrig::perception
