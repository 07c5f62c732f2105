#pragma once
// `twinrig calibrate camera`: a still camera's own noise measured from its recording, and the twin's
// photometric and structured-light models fitted to it. Method, identifiability and figures:
// docs/camera_model.md, "Calibrating a camera from its recording".
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "twinrig/perception/rgbd_frame.hpp"
#include "twinrig/sim/photometric_camera.hpp"
#include "twinrig/sim/structured_light.hpp"

namespace twinrig::scenarios {

/// How still pixels are told from moving ones and how the curves are binned.
struct StillRecordingParams {
  int min_frames = 8;                  ///< fewer frames cannot show a temporal noise
  double min_static_fraction = 0.05;   ///< fewer still pixels: the camera (or the whole view) moved
  double motion_sigmas = 6.0;          ///< a sample this many noise sds from its pixel's temporal median: motion
  double motion_floor_levels = 10.0;   ///< ... and at least this many 8-bit levels
  /// ... and at most this many: where everything moves, every pixel's spread (the noise estimate) is motion
  double motion_ceiling_levels = 48.0;
  /// ... or a pixel spreads over this many times its level's median temporal sd (depth: 1.5 times this
  /// many times its distance's): a slow move
  double motion_spread_ratio = 1.5;
  double depth_jump_m = 0.03;          ///< a depth reading this far from its pixel's median (and
  double depth_jump_fraction = 0.05;   ///< this fraction of the depth): motion
  int motion_dilate_px = 5;            ///< moving pixels (after a 3 x 3 opening) grow by this much (blurred edges, shadows)
  int level_bins = 16;                 ///< colour bins over 0..255
  double depth_bin_m = 0.25;           ///< depth bin width
  double depth_max_m = 6.0;
  int min_bin_pixels = 200;            ///< bins with fewer still pixels are not compared or fitted
};

/// Temporal noise of one colour channel over still pixels whose mean level falls in [lo, hi).
struct ColourNoiseBin {
  double lo = 0, hi = 0;
  std::int64_t pixels = 0;
  double sd = 0;  ///< levels: root of the pixels' mean temporal variance (those above 4 x the median left out)
};

/// Pooled correlation of two channels' temporal noise at the same pixel, over still pixels (clipped in no
/// channel) whose mean green level falls in [lo, hi). A camera whose channels are its own filters' samples
/// shows none; one that mixes them before its output (a colour matrix, filtering on the chip) does.
struct ChannelCorrelationBin {
  double lo = 0, hi = 0;
  std::int64_t pixels = 0;
  double red_green = 0, red_blue = 0, green_blue = 0;
};

/// Depth of still pixels whose median depth falls in [lo_m, hi_m).
struct DepthNoiseBin {
  double lo_m = 0, hi_m = 0;
  std::int64_t pixels = 0;        ///< still pixels with a reading in every frame
  double sd_m = 0;                ///< temporal standard deviation, pooled over them
  std::int64_t step_pixels = 0;   ///< of them, those showing two distinct depths or more
  double step_m = 0;              ///< median of their smallest gap between distinct depths (quantisation step)
  std::int64_t hole_pixels = 0;   ///< still pixels with a reading in some frames
  double hole_fraction = 0;       ///< fraction of their frames without one
};

/// What a still recording shows of its camera.
struct StillRecordingNoise {
  int frames = 0, width = 0, height = 0;
  bool has_depth = false;
  std::int64_t static_pixels = 0;
  double static_fraction = 0;            ///< of all pixels
  std::array<double, 3> exposure_drift{};  ///< per channel: largest |frame mean / mean - 1| over still pixels
  std::array<std::vector<ColourNoiseBin>, 3> colour;
  std::vector<ChannelCorrelationBin> correlation;  ///< by mean green level
  std::array<std::array<std::int64_t, 256>, 3> level_pixels{};  ///< still pixels by mean level, per channel
  std::array<int, 3> top_level{255, 255, 255};  ///< per channel, the level 99.9 % of still pixels stay below
  /// Per channel, the lowest and highest level any still pixel takes: the device's output range (a Kinect's
  /// is 1-254). A pixel that touches either end is clipped there and stays out of the noise curves.
  std::array<std::array<int, 2>, 3> output_range{{{0, 255}, {0, 255}, {0, 255}}};
  std::vector<DepthNoiseBin> depth;
  double never_valid_fraction = 0;       ///< still pixels with no depth in any frame
  std::vector<std::uint8_t> static_mask; ///< 1 = still, row-major
  perception::ColourImage mean_colour;   ///< temporal mean, rounded
  perception::DepthImage mean_depth;     ///< each pixel's mean depth over the frames where it reads; 0 where it never does
};

/// Measures the recording (frames of one still camera). `mask`: use these still pixels instead of
/// detecting them (the twin's frames of a recording's scene are measured on the recording's pixels).
/// @throws std::runtime_error naming `who`: too few frames, frames of different sizes, too few still pixels.
StillRecordingNoise measure_still_recording(const std::vector<perception::RgbdFrame>& frames, const StillRecordingParams& params,
                                            const std::string& who, const std::vector<std::uint8_t>* mask = nullptr);

/// One fitted (or reported) parameter, named by its preset-file key.
struct FittedValue {
  std::string key;
  double value = 0;
  double sd = 0;             ///< one standard deviation (the least-squares covariance); 0 when not fitted
  bool identifiable = true;  ///< false: the recording does not pin it down (kept at `value`, see `note`)
  std::string note;
};

struct CameraCalibrationParams {
  StillRecordingParams measure;
  sim::PhotometricConfig base_photometric;  ///< the device's preset: what is not fitted is kept
  sim::StructuredLightConfig base_sensor;
  int chart_frames = 24;                    ///< twin frames per evaluation of the colour fit
  int twin_depth_frames = 10;               ///< twin frames per simulation of the depth fit
  std::uint64_t seed = 1;
};

struct CameraCalibration {
  StillRecordingNoise recording;
  StillRecordingNoise twin;                 ///< the same measurement on the twin's frames of the recording's scene
  sim::PhotometricConfig photometric;       ///< the fitted preset
  sim::StructuredLightConfig sensor;
  std::vector<FittedValue> values;
  std::vector<std::string> not_fitted;      ///< "key: why", for the keys kept from the base preset
  double colour_worst_bin = 0;              ///< max |twin / recording - 1| of the compared colour bins
  double depth_worst_bin = 0;               ///< the same for depth sd
  double seconds = 0;                       ///< wall time of measurement and fit
};

/// Measures the recording, fits the models, measures the twin's frames of the same scene with the fit.
/// @throws std::runtime_error naming `who` (see measure_still_recording).
CameraCalibration calibrate_camera(const std::vector<perception::RgbdFrame>& frames, const CameraCalibrationParams& params,
                                   const std::string& who);

}  // namespace twinrig::scenarios

namespace twinrig::scenarios {

/// Writes `out`/preset.yaml (the fitted camera preset that a scenario's `camera.preset` names),
/// report.json (the fitted values with their sd, what was not fitted and why, both measurements),
/// still_pixels.png (the pixels measured; the others dimmed red) and noise_colour.png / noise_depth.png
/// (the recording's curves beside the twin's). `source` names the
/// recording in the files. @throws std::runtime_error naming the file that cannot be written.
void write_camera_calibration(const CameraCalibration& calibration, const std::filesystem::path& out, const std::string& source);

}  // namespace twinrig::scenarios
