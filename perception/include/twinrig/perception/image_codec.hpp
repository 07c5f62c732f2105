#pragma once
// PNG and JPEG files in memory and on disk through libpng and libjpeg-turbo, without OpenCV's codec library
// (which loads GDAL, OpenEXR, ... at start-up: docs/benchmarks.md). No OpenCV in this header; the cv::Mat
// forms (imread-like modes, BGR order) are in opencv_image.hpp.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace twinrig::perception {

/// A file that is not a PNG or JPEG we can read, or a corrupt one; the message names the file.
class ImageFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An image's samples as stored: 1 (grey), 2 (grey + alpha), 3 (RGB) or 4 (RGBA) interleaved channels
/// of 8 or 16 bits, rows top to bottom. Palette PNGs come expanded to RGB(A), grey below 8 bits to 8.
struct DecodedImage {
  int width = 0, height = 0, channels = 0;
  int bits = 8;                        ///< 8: samples8 holds the pixels; 16: samples16 (host order)
  int exif_orientation = 1;            ///< a JPEG's EXIF orientation tag (1..8; 1 = as stored)
  std::vector<std::uint8_t> samples8;
  std::vector<std::uint16_t> samples16;
};

/// Decodes PNG or JPEG bytes (told apart by their signature). `name` is used in error messages.
/// @throws ImageFileError
DecodedImage decode_image(const std::uint8_t* bytes, std::size_t size, const std::string& name);
/// Reads and decodes a file. @throws ImageFileError naming the path (missing, unreadable, corrupt).
DecodedImage read_image_file(const std::filesystem::path& path);

/// PNG's row filters: `adaptive` tries all five on each row (libpng's default, smallest for photos,
/// slowest); `none` suits noisy depth and 0 / 255 masks, `up` rendered colour and 16-bit label images
/// (docs/benchmarks.md, "What each label costs").
enum class PngFilter { adaptive, none, up };

/// PNG bytes of 8- or 16-bit samples (1-4 channels, grey / grey+alpha / RGB / RGBA order), rows
/// `stride` samples apart (0 = width * channels). Fast deflate (level 1, run-length strategy).
std::vector<std::uint8_t> encode_png(const void* samples, int width, int height, int channels, int bits, std::size_t stride = 0,
                                     PngFilter filter = PngFilter::adaptive);
/// Baseline JPEG bytes of 8-bit RGB (3 channels) or grey (1), quality 1..100, 4:2:0 chroma subsampling
/// for colour: libjpeg's defaults, as a UVC camera's MJPEG and OpenCV's imencode write them.
std::vector<std::uint8_t> encode_jpeg(const std::uint8_t* samples, int width, int height, int channels, int quality,
                                      std::size_t stride = 0);

}  // namespace twinrig::perception
