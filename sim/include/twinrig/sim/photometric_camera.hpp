#pragma once
// Photometric model of a colour camera, applied to a rendered 8-bit sRGB frame before perception sees
// it: optics (blur, vignetting; motion blur is SimulatedRgbdCamera's, which has the scene), exposure with an auto-exposure loop, a Bayer sensor with
// Poisson-Gaussian noise, the camera's processing (white balance, demosaicing, sRGB encoding, 8-bit
// quantisation) and transport compression (JPEG). Figures, sources and the check against real
// frames: docs/camera_model.md, "Photometric colour model".
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "twinrig/perception/image.hpp"

namespace twinrig::sim {

/// Colour filter array layout: the colours of the 2x2 cell at the image's top-left corner, row by row.
enum class BayerPattern { kRggb, kBggr, kGrbg, kGbrg };

/// Demosaicing of the Bayer mosaic.
enum class DemosaicMethod {
  kBilinear,   ///< bilinear interpolation of each colour plane (OpenCV's COLOR_Bayer*2RGB)
  kEdgeAware,  ///< OpenCV's edge-aware variant (COLOR_Bayer*2RGB_EA)
};

/// Every effect has a switch. With `enabled` false, or every effect off, the frame is unchanged
/// (the model's only residue is 8-bit rounding, which returns the input bytes).
/// Intensities are relative to the sensor's full scale: 0 = black, 1 = saturation.
struct PhotometricConfig {
  bool enabled = false;              ///< false: the frame passes through untouched

  // Optics (linear light).
  bool blur = true;                  ///< Gaussian point-spread function (defocus and lens blur)
  double blur_sigma_px = 0.6;        ///< PSF standard deviation, pixels
  bool vignetting = true;            ///< relative illumination 1 - s (1 - cos^4 theta) off axis
  double vignetting_strength = 0.5;  ///< s in [0, 1]: 1 = the full cos^4 law, 0 = none
  // Motion blur, applied by SimulatedRgbdCamera (it has the scene): the colour is the mean, in linear
  // light, of renders of the physics states spread evenly over the exposure, which ends at the capture.
  // Exposure time = exposure_time_s x the exposure factor (the auto-exposure loop lengthens it in a dim
  // scene), at most the frame period. Off by default: each sample is one more render.
  bool motion_blur = false;
  double exposure_time_s = 1.0 / 60.0;  ///< exposure time at exposure factor 1, s
  int motion_blur_samples = 5;          ///< renders per frame (2..32), 1 / samples of the exposure apart

  // Exposure: signal = scene x exposure x analog_gain. Exposure time changes the light collected;
  // analog gain amplifies signal and noise alike (it divides the electrons per full scale).
  double exposure = 1.0;             ///< exposure factor of the first frame (fixed when auto exposure is off)
  double analog_gain = 1.0;          ///< >= 1; noise electrons per full scale are full_well_e / analog_gain
  bool auto_exposure = false;        ///< per-frame loop on the mean luminance
  double ae_target = 0.18;           ///< mean linear luminance the loop aims at (18 % grey)
  double ae_speed = 0.5;             ///< damping in (0, 1]: exposure *= (target / mean)^speed each frame
  double exposure_min = 0.1, exposure_max = 8.0;  ///< limits of the exposure factor

  // Sensor (linear light, on the mosaic).
  bool noise = true;                 ///< Poisson shot noise and Gaussian read noise, per sample
  double full_well_e = 6000.0;       ///< electrons at full scale at unit gain (shot-noise scale)
  double read_noise_e = 10.0;        ///< read noise standard deviation, electrons (at unit gain)
  bool quantise_raw = true;          ///< the ADC: raw samples in steps of 1 / (2^adc_bits - 1)
  int adc_bits = 10;                 ///< ADC resolution, bits (8..16)

  /// Raw sensitivity of each channel's colour filter (R, G, B), in (0, 4]; relative: the most sensitive
  /// filter reaches full scale at a full-scale scene. The camera's white balance divides it out again, so
  /// it sets each channel's share of the shot noise (a weak blue filter: a noisier blue), not the colour,
  /// and every channel saturates at full output. Fitted by `twinrig calibrate camera`.
  std::array<double, 3> channel_response{1.0, 1.0, 1.0};

  // Camera processing.
  bool white_balance = true;         ///< per-channel white-balance gains (their error from neutral)
  std::array<double, 3> white_balance_gains{1.0, 1.0, 1.0};  ///< R, G, B gains on the raw signal
  bool bayer = true;                 ///< one colour per pixel through the colour filter array, then demosaicing
  BayerPattern pattern = BayerPattern::kRggb;
  DemosaicMethod demosaic = DemosaicMethod::kBilinear;
  bool tone_curve = true;            ///< the camera's contrast curve on the sRGB-encoded value e:
  double tone_contrast = 0.0;        ///< c in [-1, 1]: e - c e (1 - e)(2 e - 1); slope 1 + c at black and
                                     ///< white, 1 - c / 2 at mid-grey (c < 0: an S-curve, more mid-tone contrast)
  double tone_knee = 1.0;            ///< highlight knee: encoded level k in (0, 1] above which the slope is
  double tone_knee_slope = 1.0;      ///< s in (0, 1]; the curve is rescaled by 1 / (k + (1 - k) s) to end at 1
  // sRGB encoding and 8-bit quantisation always close the chain (the device delivers 8-bit sRGB).
  int output_min = 0;                ///< the device's output range, 8-bit levels: a Kinect v1 delivers 1-254
  int output_max = 255;              ///< (0 and 255 are its video bus's sync codes); 0 <= min < max <= 255

  // Transport.
  bool jpeg = false;                 ///< JPEG compression and decompression (MJPEG over UVC)
  int jpeg_quality = 90;             ///< libjpeg quality 1..100 (4:2:0 chroma)
};

/// The preset of a device: "kinect_v1", "xtion" or "webcam" (enabled). Throws std::invalid_argument
/// for another name.
PhotometricConfig photometric_preset(std::string_view name);
/// The names photometric_preset() accepts.
const std::vector<std::string>& photometric_preset_names();

/// Checks a configuration's ranges; throws std::invalid_argument naming the field.
void validate(const PhotometricConfig& config);

/// The device: holds the configuration and the auto-exposure state carried from frame to frame.
/// Randomness is counter-based, keyed by (seed, frame index, pixel): a frame's bytes depend only on
/// its input, the seed, its index and the exposure state, never on threads.
class PhotometricCamera {
 public:
  /// @throws std::invalid_argument for a configuration validate() rejects.
  PhotometricCamera(PhotometricConfig config, std::uint64_t seed);
  ~PhotometricCamera();
  PhotometricCamera(PhotometricCamera&&) noexcept;
  PhotometricCamera& operator=(PhotometricCamera&&) noexcept;

  /// Applies the model in place to `image` (8-bit sRGB, 3 channels RGB) for frame `frame`.
  /// `focal_px` is the focal length in pixels (vignetting angle theta = atan(r / focal_px) from the
  /// image centre). Updates the auto exposure for the next frame.
  void apply(perception::ColourImage& image, std::int64_t frame, double focal_px);

  /// Lets the auto exposure watch a still scene for `frames` frames without taking them: the metering loop
  /// on the scene's noise-free exposed luminance (clipped at full scale), as a webcam settles after a cut.
  /// No effect when auto exposure is off.
  void settle_exposure(const perception::ColourImage& scene, int frames);

  /// Exposure factor the next frame will be taken with.
  double exposure() const { return exposure_; }
  /// Mean linear luminance of the last frame's exposed signal before noise (auto-exposure metering).
  double last_mean_luminance() const { return last_mean_luminance_; }
  const PhotometricConfig& config() const { return config_; }

 private:
  struct Buffers;
  PhotometricConfig config_;
  std::uint64_t seed_ = 0;
  double exposure_ = 1.0;
  double last_mean_luminance_ = 0.0;
  std::array<std::vector<std::uint8_t>, 3> encode_lut_;  // raw 16-bit (white-balanced) -> sRGB 8-bit, per channel
  Buffers* buffers_ = nullptr;                           // scratch images, reused frame to frame
};

/// sRGB transfer functions (IEC 61966-2-1) on [0, 1].
double srgb_to_linear(double encoded);
double linear_to_srgb(double linear);
/// srgb_to_linear of each 8-bit code (code / 255), as a table.
const std::array<float, 256>& linear_of_srgb_code();

/// Noise standard deviation against mean intensity on flat patches of 8-bit images: every block of
/// `block` x `block` pixels and every channel gives a plane fit (mean and slopes) and the standard
/// deviation of its residuals; blocks steeper than `max_slope` levels/px are not flat, blocks touching an
/// end of the device's output range (`clip_low`, `clip_high`: 0 and 255, a Kinect's 1 and 254) are clipped;
/// both are skipped. Blocks are binned by their mean; a bin's figure is a quantile of the block
/// stds (the median by default; a lower quantile is less sensitive to residual texture).
struct NoiseCurveBin {
  double lo = 0, hi = 0;       ///< bin edges, 8-bit levels
  std::int64_t blocks = 0;     ///< flat blocks in the bin
  double median_std = 0;       ///< the chosen quantile (median by default) of the blocks' residual stds, levels
};
class NoiseCurve {
 public:
  explicit NoiseCurve(int bins = 16, int block = 8, double max_slope = 0.5, double quantile = 0.5, int clip_low = 0, int clip_high = 255);
  /// Adds the flat blocks of one image (any channel count).
  void add(const perception::ColourImage& image);
  /// The curve so far; bins without blocks have blocks = 0.
  std::vector<NoiseCurveBin> bins() const;

 private:
  int bins_, block_;
  double max_slope_, quantile_;
  int clip_low_, clip_high_;
  std::vector<std::vector<float>> stds_;  // per bin, each flat block's std
};

}  // namespace twinrig::sim
