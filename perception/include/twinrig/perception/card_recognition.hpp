#pragma once
// Poker-card recognition (parallel-manipulator paper, sec. 3 and 6): SURF features of the frame are
// matched against a database of card faces (K, Q, J patterns), a RANSAC homography maps each matched face
// into the frame, and the card centre is the mean of the four projected face corners (sec. 3.2).
//
// Frames and units: image pixels, x = column right, y = row down, pixel centres at integers (as in
// surf.hpp). A face's corners are the outer corners of its image, (-0.5, -0.5) .. (w - 0.5, h - 0.5) in
// the face image's own pixels. Homographies map face-image pixels (of the image as loaded) to frame pixels.
//
// Court cards are point symmetric (the lower half is the upper half turned by 180 degrees), so every
// feature of a face has a twin at the mirrored position with the same descriptor. The database records
// these twins; matching excludes a feature's twin from the ratio test's second neighbour and puts both
// candidate correspondences into RANSAC, which keeps the consistent one. The face's 180-degree turn is
// therefore undetermined: corners_px may come in either of the two orders, the centre is the same.
// No OpenCV in this header.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "twinrig/perception/homography.hpp"
#include "twinrig/perception/image.hpp"
#include "twinrig/perception/surf.hpp"

namespace twinrig::perception {

/// A card database that cannot be built: the message names the file or folder and the problem.
struct CardDatabaseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// How recognition turns colour into the grey image SURF works on (faces and frames alike).
enum class CardGrey {
  /// Luma, 0.299 R + 0.587 G + 0.114 B.
  kLuma,
  /// min(R, G, B): how much ink covers the white card, whatever its colour. Decks print the same
  /// outlines but fill them with other inks (the real deck's jack of hearts has yellow where the English
  /// pattern faces have black); in luma the two differ in contrast and even in its sign, here both are
  /// dark on white. A project choice (the paper names no conversion).
  kDarkestChannel,
};

/// How the reference faces are described.
struct CardDatabaseParams {
  /// The grey image of faces and frames (see CardGrey); one database, one choice. The darkest channel
  /// serves printed decks, whose inks differ from any database's (docs/cards.md: real photos 52 -> 62 of
  /// 67), and the twin's faces, printed the same way (flat inks in black key lines); luma remains for
  /// faces whose structure lies in their hues alone.
  CardGrey grey = CardGrey::kDarkestChannel;
  /// Faces are resized (area averaging) to this width (px, aspect kept) before SURF, so that their
  /// features are at scales the camera sees: a card in the Xtion image of the manipulator rig is
  /// 80 - 90 px wide (docs/cards.md); 120 px was the best of 100 / 110 / 120 there.
  int face_width_px = 120;
  /// Further widths (px) at which each face is described as well: cards much smaller
  /// than face_width_px in the frame keep only the coarse features of the face, which SURF's scale space
  /// finds again at a smaller face. Keypoints of every width are stored in the pixels of the face at
  /// face_width_px (one face point, one position).
  /// 90 and 65 px: the real photos' cards are 55 - 200 px wide (docs/cards.md).
  std::vector<int> extra_face_widths_px{90, 65};
  /// SURF on the faces; 0..255 intensities.
  SurfParams surf{};
  /// Two keypoints of a face are twins (point-symmetric partners) when one lies within this distance
  /// (in units of its scale s, at least 1 px) of the other's mirror position about the face centre and
  /// they share the Laplacian sign.
  double twin_tolerance = 1.0;
  /// Each face is described in several turned views (degrees; the face turned about its centre before
  /// SURF, the keypoints mapped back into the face): the frame's small cards get their SURF orientation
  /// only roughly right, and a database feature from a view near the card's turn matches better.
  std::vector<double> view_angles_deg{0.0, 30.0, 60.0, 90.0, 120.0, 150.0};
};

/// One reference face: its SURF features (in the resized face image), the twin of each keypoint and the
/// geometry of the face.
struct CardReference {
  std::string label;                        ///< e.g. "KH" (rank letter, suit letter)
  int width = 0, height = 0;                ///< face image as loaded (px)
  double scale_x = 1.0, scale_y = 1.0;      ///< resized / loaded width and height
  SurfFeatures features;                    ///< keypoints (of every view) in resized-face pixels
  /// Per keypoint: true if a keypoint of the same Laplacian sign (of any view) lies at its mirror position
  /// about the face centre, i.e. the feature belongs to the point-symmetric pattern.
  std::vector<std::uint8_t> twin;
  std::array<Eigen::Vector2d, 4> corners;   ///< face corners in loaded-face pixels: TL, TR, BR, BL
};

/// The card database of the paper (sec. 6: "poker K, Q and J patterns to construct the database").
class CardDatabase {
 public:
  /// Adds a face (RGB, any size >= 32 x 32 px) under `label`.
  /// @throws CardDatabaseError on an empty label, a label already present, an unusable image or a grey
  /// conversion other than that of the faces already added.
  void add(const std::string& label, const ColourImage& face, const CardDatabaseParams& params = {});
  /// Every <label>.png in `folder` (sorted by name) or, when `labels` is not empty, exactly those labels.
  /// @throws CardDatabaseError naming the folder or file when it is missing, unreadable or not an image,
  /// or when the folder holds no PNG.
  static CardDatabase load_folder(const std::filesystem::path& folder, const std::vector<std::string>& labels = {},
                                  const CardDatabaseParams& params = {});
  const std::vector<CardReference>& cards() const { return cards_; }
  std::size_t size() const { return cards_.size(); }
  /// Index of a label, or -1.
  int find(const std::string& label) const;
  /// The grey conversion of the faces (that of the first add; frames are converted the same way).
  CardGrey grey() const { return grey_; }

 private:
  std::vector<CardReference> cards_;
  CardGrey grey_ = CardGrey::kDarkestChannel;
};

/// Reads an 8-bit RGB PNG (or any image OpenCV reads; grey becomes RGB). An image with an alpha channel
/// is composited over white (card stock): a face with transparent rounded corners gets white corners, not
/// the black that dropping the alpha channel leaves there.
/// @throws CardDatabaseError naming the file when it is missing or cannot be decoded.
ColourImage read_colour_image(const std::filesystem::path& file);

/// Parameters of recognise_cards. Defaults were set on the manipulator rig's Xtion view
/// (docs/cards.md); each is a project choice, the paper gives no numbers.
struct CardRecognitionParams {
  /// SURF on the frame (the database's grey, 0..255). A lower threshold than the default
  /// keeps enough keypoints on cards that are only 80 - 90 px wide.
  SurfParams surf = [] {
    SurfParams s;
    s.hessian_threshold = 20.0;
    s.octaves = 3;
    return s;
  }();
  /// Ratio test over the whole database (nearest / nearest rival; the same face point in another view
  /// and its mirror image are not rivals).
  double max_ratio = 0.8;
  /// Court cards of one rank share their figure: a frame feature whose nearest database features are the
  /// same face point on several cards (same face size, within max(2 px, 1.5 s)) is not rejected by the
  /// ratio test but votes for each of those cards; among the candidates found at one place the one with the
  /// most inliers (its own, unshared features decide) is kept. Off: the rival is any other card's feature.
  bool shared_points_vote = true;
  /// RANSAC: 3.5 px, because a real deck's art is not quite the database's and its matched points sit a
  /// little off the face's homography (docs/cards.md: 2.5 px loses two of the 67 real photos).
  HomographyRansacParams ransac = [] {
    HomographyRansacParams r;
    r.threshold_px = 3.5;
    r.max_iterations = 10000;
    return r;
  }();
  /// Guided re-matching after the first fit (0: off): frame features within this distance (px) of a
  /// projected face feature of the same Laplacian sign, with descriptor distance below guided_max_distance,
  /// enter a second RANSAC fit, which is kept if it has at least as many inliers.
  double guided_radius_px = 2.0;
  double guided_max_distance = 0.5;  ///< unit-length descriptors: 0..2
  int min_inliers = 10;              ///< accepted detections have at least this many inlier frame features
  /// ... of which at least this many had their nearest database feature on this card ("distinct"): a
  /// feature on the card's own artwork always does, one on a point it shares with other faces (the frame
  /// and corner indices are common to all, a figure to its rank) only when this card's copy is the nearest.
  int min_distinct_inliers = 10;
  /// Inliers among the frame features this card won outright / those features.
  double min_inlier_ratio = 0.3;
  double min_side_px = 15.0;         ///< every side of the projected quadrilateral at least this long
  double max_area_fraction = 0.5;    ///< its area at most this share of the frame
  /// The projected aspect (mean long side / mean short side) within [a / f, a f] of the face's aspect a.
  double max_aspect_factor = 1.6;
};

/// One recognised card.
struct CardDetection {
  std::string label;                         ///< database label, e.g. "KD"
  int database_index = -1;                   ///< index in CardDatabase::cards()
  Eigen::Matrix3d homography = Eigen::Matrix3d::Identity();  ///< face-image px -> frame px
  std::array<Eigen::Vector2d, 4> corners_px; ///< the face's corners in the frame (see the header note)
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  ///< projected_centre of the corners (paper sec. 3.2)
  int inliers = 0;                           ///< frame features consistent with the homography
  int distinct_inliers = 0;                  ///< of them, those whose nearest database feature is on this card
  int matches = 0;                           ///< frame features matched to this card
};

/// Recognises the database's cards in an RGB frame: SURF on the frame's grey image (the database's
/// CardGrey conversion); every frame feature matched to
/// its nearest database feature (same Laplacian sign) with the ratio test against the nearest rival over
/// the whole database, so that it votes for one card at most; per card a RANSAC homography from its
/// matches (each paired with the mirrored face point too, see the header note), refined by guided
/// re-matching (see CardRecognitionParams::guided_radius_px); acceptance tests (min_inliers, min_inlier_ratio,
/// the projected quadrilateral convex, sides >= min_side_px, area <= max_area_fraction of the frame, aspect
/// near the face's). Several cards at once: each database card is found at most once (a deck holds one of
/// each); candidates are accepted in order of decreasing inliers, and one whose centre lies inside an
/// already accepted card's quadrilateral is dropped (two faces sharing a rank letter or pips). Results come
/// in that order. Deterministic (RANSAC seeded from params.ransac.seed and the card index).
/// @throws std::invalid_argument if the frame is not 3-channel or is empty.
std::vector<CardDetection> recognise_cards(const ColourImage& frame, const CardDatabase& db,
                                           const CardRecognitionParams& params = {});

/// Grey (0..255, rounded) of an RGB image: 0.299 R + 0.587 G + 0.114 B.
Image<std::uint8_t> to_grey(const ColourImage& rgb);
/// Grey (0..255) of an RGB image by the given conversion (see CardGrey).
/// @throws std::invalid_argument if the image is not 3-channel or is empty.
Image<std::uint8_t> to_grey(const ColourImage& rgb, CardGrey grey);

}  // namespace twinrig::perception
