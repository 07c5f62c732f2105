#pragma once
// perception::Image and cv::Mat: views without a copy, and the RGB <-> BGR copies that OpenCV's drawing and
// I/O need. OpenCV's headers are heavy: include this in .cpp files only, never in a widely included header.
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <vector>
#include <type_traits>

#include "twinrig/perception/image.hpp"

namespace twinrig::perception {

/// The OpenCV type of an Image<T> with `channels` channels (8-bit, 16-bit unsigned or 32-bit float).
template <class T>
int opencv_type(int channels) {
  static_assert(std::is_same_v<T, std::uint8_t> || std::is_same_v<T, std::uint16_t> || std::is_same_v<T, float>,
                "no OpenCV type for this pixel type");
  if constexpr (std::is_same_v<T, std::uint8_t>) return CV_8UC(channels);
  else if constexpr (std::is_same_v<T, std::uint16_t>) return CV_16UC(channels);
  else return CV_32FC(channels);
}

/// A cv::Mat over the image's pixels, no copy: valid while `image` lives and keeps its size.
template <class T>
cv::Mat mat_view(Image<T>& image) {
  return cv::Mat(image.height, image.width, opencv_type<T>(image.channels), image.data.data());
}
/// The same over a const image; the caller must not write through it (OpenCV has no const Mat).
template <class T>
cv::Mat mat_view(const Image<T>& image) {
  return mat_view(const_cast<Image<T>&>(image));
}

/// A copy of a cv::Mat of Image<T>'s pixel type (any channel count; continuous or not).
template <class T>
Image<T> image_of(const cv::Mat& m) {
  Image<T> out(m.cols, m.rows, m.channels());
  if (m.type() != opencv_type<T>(m.channels())) throw std::invalid_argument("image_of: the cv::Mat has another pixel type");
  cv::Mat dst = mat_view(out);
  m.copyTo(dst);
  return out;
}

/// The RGB image as a BGR cv::Mat copy (OpenCV's channel order, for drawing and its codecs).
cv::Mat to_bgr(const ColourImage& rgb);
/// A BGR CV_8UC3 cv::Mat as an RGB image. @throws std::invalid_argument for another type.
ColourImage from_bgr(const cv::Mat& bgr);

/// How read_mat gives a file's pixels, as cv::imread's flags of the same name.
enum class ImreadMode {
  unchanged,  ///< channels and bit depth as stored (BGR / BGRA order); no EXIF orientation
  colour,     ///< 8-bit BGR: grey replicated, alpha dropped, 16 bits cut to 8; a JPEG's EXIF orientation applied
  any_depth,  ///< one channel (colour converted to grey) at the file's bit depth; EXIF orientation applied
};
/// A PNG or JPEG file (image_codec.hpp) as a cv::Mat. @throws ImageFileError naming the path.
cv::Mat read_mat(const std::filesystem::path& path, ImreadMode mode);
/// PNG bytes of an 8- or 16-bit cv::Mat with 1 (grey), 3 (BGR) or 4 (BGRA) channels.
std::vector<std::uint8_t> png_of(const cv::Mat& image);

}  // namespace twinrig::perception
