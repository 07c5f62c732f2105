#pragma once
// Validation of the rig programs' perception on labelled real recordings: the unmodified perception
// runs over every file of a folder whose `labels.csv` gives the truth (the formats of shared/real/, see
// docs/validation.md), and the outcome is reported per class with a confusion matrix and the misses.
// The same report type is filled from twin runs, so that twin and real print side by side.
// No OpenCV in this header.
#include <filesystem>
#include <array>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "twinrig/perception/card_recognition.hpp"
#include "twinrig/perception/gesture.hpp"

namespace twinrig::apps {

/// A dataset that cannot be read: the message names the file (and line) and what was expected.
struct DatasetError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One row of a `labels.csv`: `file,label` (a header row naming the columns may come first).
struct LabelledFile {
  std::string file;   ///< relative to the folder of labels.csv
  std::string label;
  int line = 0;       ///< line in labels.csv (1-based)
};

/// Reads `<folder>/labels.csv`: `file,label` rows, after a header row when the first row names no file
/// (neither a file in the folder nor a name with an extension, e.g. `file,count`); blank lines and lines
/// starting with '#' are skipped. @throws DatasetError naming the file and line for a missing file, a row
/// without two fields, a file listed twice, or a listed file that is not in the folder (with the count
/// and the first names).
std::vector<LabelledFile> read_labels_csv(const std::filesystem::path& folder);
/// The same for a CSV file anywhere whose rows name files of `folder`.
std::vector<LabelledFile> read_labels_file(const std::filesystem::path& csv, const std::filesystem::path& folder);

/// One file's outcome.
struct ValidationCase {
  std::string file;     ///< path as listed in labels.csv (or a twin render's name)
  std::string truth;    ///< the label
  std::string answer;   ///< what the perception said; kNoAnswer when it found nothing
  std::string detail;   ///< a short note (e.g. inliers, palm radius)
  bool correct() const { return truth == answer; }
};

inline constexpr const char* kNoAnswer = "none";

/// Per-class rates, confusion matrix and misses of a classification over a labelled set.
struct ClassificationReport {
  std::string task;                   ///< "gestures" or "cards"
  std::string source;                 ///< folder or scenario it came from
  std::vector<ValidationCase> cases;  ///< in the order of labels.csv

  /// Classes seen as truth, in a stable order (numeric labels numerically, then the rest by name).
  std::vector<std::string> classes() const;
  /// Correct / total for one true class (0 when it has no case).
  double rate(const std::string& truth) const;
  int count(const std::string& truth) const;
  double overall_rate() const;
  int correct_count() const;
  /// Answers that name another class (a miss that found nothing is not wrong, only missed).
  int wrong_count() const;
  /// confusion()[truth][answer] = cases.
  std::map<std::string, std::map<std::string, int>> confusion() const;
};

/// Finger counting (count_fingers) on every photo of a hand folder: labels are the finger count
/// (0-5) or "none" for a frame without a hand; the answer is the count, or "none" when no hand was found.
/// With `masks_dir`, writes for every miss <masks_dir>/<file>.png: the photo beside the skin mask, the
/// hand (grey), the palm R_p2 (blue) and the components of F_R (green counted, red not). With
/// `background`, that image (the fixed camera's empty scene) is the background frame of every photo.
/// @throws DatasetError for an unreadable labels.csv or image, or a photo of another size than the background.
ClassificationReport validate_gestures(const std::filesystem::path& folder, const perception::GestureParams& params = {},
                                       const std::filesystem::path& masks_dir = {}, const std::filesystem::path& background = {});

/// The conditions of a hand set, measured from its images alone (never its labels or rates): what the twin
/// must reproduce to predict the counter on that set (`twinrig validate --match`, docs/validation.md).
struct HandSetConditions {
  std::string source;
  int width = 0, height = 0;       ///< the photos' size, px (the most common one)
  int photos = 0;                  ///< listed photos read
  int hands = 0;                   ///< of them, with a hand found (the ones measured)
  /// The wall: median sRGB colour (0-255) of the image borders outside the hand, or of the background
  /// frame; the spread of the border's brightness within a photo (median over photos, 8-bit levels):
  /// a plain wall is a few levels, clutter tens.
  std::array<double, 3> wall_srgb{};
  double wall_spread = 0;
  /// The skin: the hands' mean sRGB colours at the 10th, 50th and 90th percentile of their saturation
  /// (S of eq. 8), and those saturations.
  std::array<std::array<double, 3>, 3> skin_srgb{};
  std::array<double, 3> skin_saturation{};
  /// The hand's scale: palm radius (distance-transform maximum) over the shorter image side, 10th / 50th
  /// / 90th percentile.
  std::array<double, 3> palm_radius{};
  double skin_at_border = 0;       ///< share of hands whose skin reaches the image border (a bare arm or wrist cut by it)
  /// Where the palm centre is: its median height over the half-image (+ up from the centre) and the 90th
  /// percentile of its distance across from the centre over the half-image.
  double palm_height = 0, palm_across = 0;
  /// The fingers' spread: per photo with two fingers or more counted apart, the median angle between
  /// neighbouring fingers (their F_R components' centroids seen from the palm centre; gaps over 40 deg,
  /// the thumb's, left out), deg at the 10th / 50th / 90th percentile over those photos; 0 without any.
  std::array<double, 3> finger_gap_deg{};
};

/// Measures a hand folder's conditions with the counter's own segmentation. Every photo listed in
/// labels.csv is read (the labels are not). `background`: the fixed camera's empty scene, if any.
/// @throws DatasetError naming the folder when fewer than `min_hands` photos show a hand (too small to
/// measure), or for an unreadable labels.csv or image.
HandSetConditions measure_hand_conditions(const std::filesystem::path& folder, const perception::GestureParams& params = {},
                                          const std::filesystem::path& background = {}, int min_hands = 10);

/// The conditions as lines of text (for the report).
std::string format_conditions(const HandSetConditions& c);

/// Card recognition (recognise_cards) on every photo of a card folder against the faces in `database`
/// (every <label>.png there, label = rank letter + suit letter). Labels name the rank (king, queen, jack,
/// or K, Q, J); the answer is the rank of the detection with the most inliers, or "none".
/// @throws DatasetError / perception::CardDatabaseError for unreadable files.
ClassificationReport validate_cards(const std::filesystem::path& folder, const std::filesystem::path& database,
                                    const perception::CardDatabaseParams& db_params = {},
                                    const perception::CardRecognitionParams& params = {});

/// The rank name (king, queen, jack) of a card label's first letter (K, Q, J), or the label itself.
std::string rank_name(const std::string& label);

/// Prints the per-class table, the confusion matrix and up to `worst` misses. With `twin`, prints the
/// twin's rate beside each real rate (classes of either) and both rates over the classes both have ("both").
std::string format_report(const ClassificationReport& real, const ClassificationReport* twin = nullptr, int worst = 10);

/// Writes a PNG mosaic of the misses (each tile the photo scaled to `tile_width` px with its truth and
/// answer written on it); writes nothing and returns false when there is no miss.
bool write_miss_mosaic(const ClassificationReport& report, const std::filesystem::path& folder,
                       const std::filesystem::path& png, int tile_width = 200, int columns = 6);

/// Depth quantisation measured on depth frames: per depth bin, the median gap between neighbouring
/// distinct depth values of each frame, beside the gap a structured-light camera with the given focal
/// length (px), baseline (m) and disparity subdivision predicts: z^2 / (f b subpixel).
struct DepthStepBin {
  double z_min = 0, z_max = 0;   ///< m
  double median_gap_m = 0;
  double predicted_gap_m = 0;    ///< at the bin's mean depth of the measured gaps
  int gaps = 0;                  ///< gaps measured in the bin
  double ratio() const { return predicted_gap_m > 0 ? median_gap_m / predicted_gap_m : 0; }
};
struct DepthStepReport {
  std::string source;
  double focal_px = 0, baseline_m = 0, subpixel = 8;
  std::vector<DepthStepBin> bins;
  /// The focal length the measured gaps imply: the median over the bins of f / ratio, px.
  double fitted_focal_px = 0;
};

/// Measures the depth steps of every depth image (16-bit PNG, `depth_scale` units per metre, 0 = none)
/// listed in `<folder>/depth.txt` (TUM layout) or, without it, of every PNG in `<folder>/depth/`.
/// Only bins with at least `min_gaps` gaps are kept. @throws DatasetError for an unreadable folder or file.
DepthStepReport measure_depth_steps(const std::filesystem::path& folder, double focal_px, double baseline_m,
                                    double subpixel = 8, double depth_scale = 5000, double bin_m = 0.5, int min_gaps = 20);

/// The same measurement on depth images held in memory (metres, 0 = none).
DepthStepReport measure_depth_steps(const std::vector<perception::DepthImage>& frames, double focal_px, double baseline_m,
                                    double subpixel = 8, double bin_m = 0.5, int min_gaps = 20);

/// The bins side by side with their ratio to the prediction, and the fitted focal length.
std::string format_depth_report(const DepthStepReport& real, const DepthStepReport* twin = nullptr);

}  // namespace twinrig::apps
